// The report of a run: one warning per kind, the summary lines, the CSV files.
#include "app/run_report.hpp"

#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <set>
#include <cstdio>
#include <iterator>
#include <stdexcept>
#include <string>

#include "common/error.hpp"
#include "common/memory.hpp"
#include "metrics/csv.hpp"
#include "volume/scalar.hpp"

namespace tvvr::app {

namespace {

// What masked voxels look like in the frames: the map's NaN colour and opacity (after
// --nan-color, --nan-opacity and --opacity-scale), and where they came from.
std::string nan_drawing(const render::transfer_function& tf, const render_args& a) {
    if (!tf.nan_color)
        return "they are transparent: the colour map \"" + tf.name + "\" has no NanColor (--nan-color R,G,B draws them)";
    const auto& c = *tf.nan_color;
    const double opacity = std::clamp(c[3] * tf.opacity_scale, 0.0, 1.0);
    char text[160];
    std::snprintf(text, sizeof text, "drawn in the NaN colour %g,%g,%g at opacity %g", c[0], c[1], c[2], opacity);
    const std::string colour = a.nan_color.empty() ? "the colour map's NanColor" : "--nan-color";
    const std::string alpha = a.nan_opacity.empty() ? "" : ", --nan-opacity";
    return std::string(text) + " (" + colour + alpha + (opacity == 0 ? ": as empty space" : "") + ")";
}

}  // namespace

int report_run(const run_report& rep) {
    const render_args& a = rep.a;
    const pipeline::run_plan& plan = rep.plan;
    const pipeline::result& r = rep.r;
    const series& s = *plan.input;
    const int P = plan.flow.processors, L = rep.L;
    const bool auto_l = plan.flow.auto_partitions();
    if (!a.quiet && !r.placement_note.empty()) std::fprintf(stderr, "tvvr: %s\n", r.placement_note.c_str());

    std::uint64_t nonfinite = 0;
    for (const auto& n : r.log.nodes) nonfinite += n.nonfinite_voxels;
    if (nonfinite > 0)  // the frames are made; the line says what those voxels look like in them
        std::fprintf(stderr, "tvvr: %s: %llu voxels were masked (%s) over %zu frame%s; %s\n", rep.dataset_label.c_str(),
                     static_cast<unsigned long long>(nonfinite),
                     plan.view.tf.scale == render::value_scale::log ? "NaN, infinite or <= 0 on the log scale; fill values are NaN"
                                                               : "NaN or infinite; fill values are NaN",
                     r.log.frames.size(), r.log.frames.size() == 1 ? "" : "s", nan_drawing(plan.view.tf, a).c_str());
    {
        // Nothing clips silently: the steps whose voxels fall outside the range, and how many.
        std::uint64_t clipped = 0, seen = 0;
        std::string steps;
        int listed = 0, with = 0;
        // Counted once per step: a step shown by several frames (--frames) is one step's voxels.
        std::set<int> counted;
        for (const auto& f : r.log.frames) {
            if (std::isnan(f.clipped) || !counted.insert(f.step).second) continue;
            seen += static_cast<std::uint64_t>(s.dims.count());
            if (f.clipped <= 0) continue;
            clipped += static_cast<std::uint64_t>(f.clipped);
            ++with;
            if (listed++ < 8) steps += (steps.empty() ? "" : ", ") + std::to_string(f.step);
        }
        if (with > 8) steps += " and " + std::to_string(with - 8) + " more";
        if (clipped > 0)
            std::fprintf(stderr,
                         "tvvr: warning: %s: %.3g%% of the voxels (%llu) lie outside the range %g .. %g (from %s) and "
                         "were clipped to its ends, in steps %s\n",
                         rep.dataset_label.c_str(), 100.0 * static_cast<double>(clipped) / static_cast<double>(seen),
                         static_cast<unsigned long long>(clipped), plan.range.range.lo, plan.range.range.hi,
                         pipeline::range_source_name(plan.range.source), steps.c_str());
    }
    // The CSVs hold exactly the frames that appeared, also when the run failed or was stopped.
    if (!plan.output.metrics_csv.empty()) metrics::write_frames_csv(plan.output.metrics_csv, r.log);
    const bool complete = !r.log.frames.empty();
    metrics::derived d;
    if (complete) d = metrics::derive(r.log);
    if (!plan.output.summary_csv.empty() && complete) {
        char img[32];
        std::snprintf(img, sizeof img, "%dx%d", plan.view.camera.width, plan.view.camera.height);
        const std::vector<std::string> values = {std::to_string(P),
                                                 std::to_string(L),
                                                 std::to_string(plan.io.readahead),
                                                 img,
                                                 pipeline::distribution_name(plan.flow.dist),
                                                 pipeline::sync_name(plan.flow.sync),
                                                 std::string(name_in(composite::strategy_names, plan.flow.compositor)),
                                                 io::backend_name(r.backend),
                                                 metrics::csv::format(plan.io.bandwidth_mbps),
                                                 plan.io.direct ? "1" : "0",
                                                 r.pinned ? "1" : "0",
                                                 auto_l ? "auto" : "fixed",
                                                 metrics::csv::format(rep.calibration_s),
                                                 rep.dataset_label,
                                                 std::to_string(sysconf(_SC_NPROCESSORS_ONLN)),
                                                 std::to_string(plan.memory_budget),
                                                 std::to_string(peak_resident_bytes())};
        if (values.size() != std::size(pipeline::summary_option_columns)) throw std::logic_error("summary: a value per column");
        std::vector<std::pair<std::string, std::string>> row;
        for (std::size_t i = 0; i < values.size(); ++i) row.emplace_back(pipeline::summary_option_columns[i], values[i]);
        metrics::append_summary_csv(plan.output.summary_csv, row, d);
    }
    if (!a.quiet) {
        if (r.signal) std::fprintf(stderr, "tvvr: stopped by signal %d: frames in flight were dropped\n", r.signal);
        if (complete) {
            const std::string where =
                plan.output.write_frames
                    ? " in " + plan.output.out_dir.string() + "/ (" + std::string(name_in(pipeline::frame_format_names, plan.output.format)) + ")"
                    : " (no output)";
            std::printf("tvvr: %d frames of %s (%lldx%lldx%lld %s)%s\n", d.frames, rep.dataset_label.c_str(),
                        static_cast<long long>(s.dims.x), static_cast<long long>(s.dims.y),
                        static_cast<long long>(s.dims.z), std::string(scalar_name(s.type)).c_str(), where.c_str());
            const pipeline::resolved_range& rr = plan.range;
            std::string from = pipeline::range_source_name(rr.source);
            if (rr.source == pipeline::range_source::scan) {
                const std::size_t read = rr.scanned.size() - rr.cached.size();
                from = "a scan of all " + std::to_string(rr.scanned.size()) + " steps";
                if (read == 0) {
                    from += ", every one from the min/max cache: nothing read";
                } else {
                    if (!rr.cached.empty()) from += " (" + std::to_string(rr.cached.size()) + " from the min/max cache)";
                    from += ", in the start-up latency; ";
                    from += rr.kept >= static_cast<int>(plan.read_steps.size())
                                ? "read once: the scan's reads are the frames' reads"
                                : rr.kept == 0 ? std::string("streamed: the run reads every step again")
                                : "streamed: the run reads again every step but the first" +
                                      (rr.kept == 1 ? std::string() : " " + std::to_string(rr.kept)) + ", kept from the scan";
                }
            }
            if (rr.mode == pipeline::range_mode::per_step)
                std::printf("  range per-step: each frame by its own step's min/max, %g .. %g over the run (from %s)\n",
                            rr.range.lo, rr.range.hi, from.c_str());
            else
                std::printf("  range %g .. %g (from %s)\n", rr.range.lo, rr.range.hi, from.c_str());
            if (!s.geometry_override.empty())
                std::printf("  geometry: %s for every step (given on the command line, instead of the files')\n",
                            s.geometry_override.c_str());
            else if (!s.step_geometry.empty())
                std::printf("  geometry: spacing or origin change between steps; each step is drawn where its world box is\n");
            std::printf("  P=%d L=%d K=%d  distribution=%s sync=%s io=%s%s\n", P, L, plan.io.readahead,
                        pipeline::distribution_name(plan.flow.dist), pipeline::sync_name(plan.flow.sync),
                        io::backend_name(r.backend), r.pinned ? " pinned" : "");
            {
                auto mb = [](std::uint64_t b) { return static_cast<double>(b) / 1e6; };
                std::string k;
                if (plan.io.readahead < plan.io.readahead_asked)
                    k = "; --readahead " + std::to_string(plan.io.readahead_asked) + " lowered to " +
                        std::to_string(plan.io.readahead) + " to fit it";
                if (plan.flow.window < (plan.flow.sync == pipeline::sync_mode::lockstep ? 1 : 2))
                    k += "; each node works on one frame at a time (not two) to fit it";
                std::printf("  memory: peak resident %.1f MB, planned at most %.1f MB, budget %.1f MB%s%s\n",
                            mb(peak_resident_bytes()), mb(plan.memory_bytes), mb(plan.memory_budget),
                            plan.budget_given ? " (--memory-budget)" : " (default: half of the usable memory)", k.c_str());
            }
            std::printf("  start-up latency %.3f s, overall %.3f s, inter-frame %.4f s (largest gap %.4f s)\n",
                        d.startup_latency_s, d.overall_s, d.interframe_s, d.gap_max_s);
            if (auto_l)
                std::printf("  of which the calibration's frames took %.3f s (rendered once, part of the run)\n",
                            rep.calibration_s);
            std::printf("  per step: read %.4f s, then %.4f s to its group (distribution, queues), t_or %.4f s; "
                        "node utilisation %.0f%% (compute only), host I/O %.0f%%\n",
                        d.t_io_mean_s, d.t_wait_mean_s, d.t_or_mean_s, 100 * d.node_utilisation, 100 * d.io_utilisation);
        }
    }
    for (const auto& [step, why] : r.skipped) std::fprintf(stderr, "tvvr: skipped step %d: %s\n", step, why.c_str());
    if (r.error) std::rethrow_exception(r.error);  // main prints it as one line
    // --on-error skip that skipped everything made nothing: that is not a success.
    if (!r.signal && r.log.frames.empty() && !r.skipped.empty())
        throw error(rep.dataset_label + ": every one of the " + std::to_string(r.skipped.size()) +
                    " steps was skipped (--on-error skip); no frame was made");
    return r.signal ? 128 + r.signal : 0;
}

}  // namespace tvvr::app
