// Parsing of the render options, the progress line, the summary, and the CSV files of a run.
#include "app/render_options.hpp"

#include <unistd.h>

#include <chrono>
#include <cmath>
#include <cstdio>

#include "common/error.hpp"
#include "metrics/csv.hpp"
#include "model/choose.hpp"
#include "output/frame.hpp"
#include "pipeline/auto_partition.hpp"
#include "volume/raw.hpp"
#include "volume/series.hpp"

namespace tvvr::app {
namespace {

template <class E>
E pick(const std::string& value, const char* option, std::initializer_list<std::pair<const char*, E>> choices) {
    std::string valid;
    for (const auto& [name, e] : choices) {
        if (value == name) return e;
        valid += (valid.empty() ? "" : ", ") + std::string(name);
    }
    throw tvvr::error(std::string(option) + " " + value + ": expected one of " + valid);
}

std::array<float, 3> parse_rgb(const std::string& s) {
    std::array<float, 3> c{};
    double r, g, b;
    char tail;
    if (std::sscanf(s.c_str(), "%lf,%lf,%lf%c", &r, &g, &b, &tail) != 3 || !(r >= 0 && r <= 1 && g >= 0 && g <= 1 && b >= 0 && b <= 1))
        throw tvvr::error("--background " + s + ": expected R,G,B with each in [0, 1]");
    c = {static_cast<float>(r), static_cast<float>(g), static_cast<float>(b)};
    return c;
}

void parse_image(const std::string& s, tvvr::camera_params& cam) {
    int w = 0, h = 0;
    char tail;
    if (std::sscanf(s.c_str(), "%dx%d%c", &w, &h, &tail) != 2 || w < 1 || h < 1 || w > 16384 || h > 16384)
        throw tvvr::error("--image " + s + ": expected WxH with 1 <= W, H <= 16384");
    cam.width = w;
    cam.height = h;
}

int cores() { return static_cast<int>(sysconf(_SC_NPROCESSORS_ONLN)); }

// One line on a terminal, rewritten in place: frames done, frames per second, ETA.
struct progress {
    bool on = false;
    int P = 0, L = 0;
    std::chrono::steady_clock::time_point t0 = std::chrono::steady_clock::now();
    void operator()(int done, int total) const {
        if (!on) return;
        const double t = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
        const double fps = t > 0 ? done / t : 0;
        const double eta = fps > 0 ? (total - done) / fps : 0;
        std::fprintf(stderr, "\r  frame %d/%d  %.1f fps  ETA %.1f s  P=%d L=%d   ", done, total, fps, eta, P, L);
        if (done == total) std::fprintf(stderr, "\n");
        std::fflush(stderr);
    }
};

}  // namespace

void add_render_options(CLI::App* sub, render_args& a, bool with_input) {
    add_input_options(sub, a, with_input, "value range lo,hi of the transfer function");
    sub->add_option("-o,--output", a.out, "directory for the frames")->capture_default_str();
    sub->add_option("-P,--processors", a.processors, "rendering nodes (default: the number of cores)");
    sub->add_option("-L,--partitions", a.partitions, "groups of P/L nodes, an integer dividing P, or auto")->capture_default_str();
    sub->add_option("--criterion", a.criterion, "what -L auto minimises: overall, startup or interframe")->capture_default_str();
    sub->add_option("--readahead", a.readahead, "steps the host reads ahead (0: read each step when needed)")->capture_default_str();
    sub->add_option("--io", a.io, "I/O backend: auto, uring or pread")->capture_default_str();
    sub->add_option("--io-bandwidth", a.bandwidth_mbps, "limit reads to MBPS (10^6 bytes/s), 0 = unlimited")->capture_default_str();
    sub->add_flag("--direct", a.direct, "O_DIRECT reads (buffered where the file system refuses)");
    sub->add_option("--distribution", a.dist, "slices, bricks or direct (a store from tvvr convert)")->capture_default_str();
    sub->add_option("--sync", a.sync, "dataflow or lockstep")->capture_default_str();
    sub->add_option("--pin", a.pin, "pin nodes to cores: auto, on or off")->capture_default_str();
    sub->add_option("--format", a.format, "exr, png or both")->capture_default_str();
    sub->add_flag("--no-output", a.no_output, "render but write no frames (for measurement)");
    sub->add_option("--metrics", a.metrics, "write one CSV row per frame to FILE");
    sub->add_option("--summary", a.summary, "append one CSV row for the run to FILE");
    sub->add_flag("-q,--quiet", a.quiet, "no progress line and no summary");
    sub->add_flag("--resume", a.resume, "keep frames that exist and read back valid; render the rest");
    sub->add_option("--on-error", a.on_error, "a step that cannot be read: stop the run, or skip the step")->capture_default_str();
    sub->add_option("--azimuth", a.azimuth, "camera azimuth in degrees")->capture_default_str();
    sub->add_option("--elevation", a.elevation, "camera elevation in degrees")->capture_default_str();
    sub->add_option("--distance", a.distance, "camera distance in volume diagonals")->capture_default_str();
    sub->add_option("--fov", a.fov, "vertical field of view in degrees")->capture_default_str();
    sub->add_flag("--ortho", a.ortho, "orthographic projection");
    sub->add_option("--image", a.image, "frame size WxH")->capture_default_str();
    sub->add_option("--orbit", a.orbit, "turn the camera by DEG per frame")->capture_default_str();
    sub->add_option("--background", a.background, "R,G,B of PNG frames, each in [0, 1]")->capture_default_str();
    sub->add_option("--tf", a.tf, "transfer function: a preset or a ParaView colour-map JSON file")->capture_default_str();
    sub->add_option("--step", a.step, "sample distance in voxels")->capture_default_str();
    sub->add_option("--shading", a.shading, "on or off")->capture_default_str();
    sub->add_option("--ert", a.ert, "early ray termination opacity (1 disables it)")->capture_default_str();
    sub->add_option("--compositor", a.compositor, "auto, binary-swap or direct-send")->capture_default_str();
}

int run_render(const render_args& a, const std::string& dataset_label) {
    const raw_options raw = parse_input_options(a);

    pipeline::options o;
    o.processors = a.processors > 0 ? a.processors : cores();
    if (a.processors < 0) throw tvvr::error("-P " + std::to_string(a.processors) + ": the number of processors must be at least 1");
    const bool auto_l = a.partitions == "auto";
    const model::criterion criterion = model::parse_criterion(a.criterion);
    if (!auto_l) {
        try {
            std::size_t used = 0;
            o.partitions = std::stoi(a.partitions, &used);
            if (used != a.partitions.size()) throw std::invalid_argument("");
        } catch (const std::exception&) {
            throw tvvr::error("-L " + a.partitions + ": expected an integer dividing P, or auto");
        }
    }
    o.readahead = a.readahead;
    o.io.backend = pick<io::backend_kind>(a.io, "--io", {{"auto", io::backend_kind::automatic}, {"uring", io::backend_kind::uring}, {"pread", io::backend_kind::pread}});
    if (!(a.bandwidth_mbps >= 0)) throw tvvr::error("--io-bandwidth: must be 0 (unlimited) or more");
    o.io.bandwidth_mbps = a.bandwidth_mbps;
    o.io.direct = a.direct;
    o.dist = pick<pipeline::distribution>(a.dist, "--distribution", {{"slices", pipeline::distribution::slices}, {"bricks", pipeline::distribution::bricks}, {"direct", pipeline::distribution::direct}});
    o.sync = pick<pipeline::sync_mode>(a.sync, "--sync", {{"dataflow", pipeline::sync_mode::dataflow}, {"lockstep", pipeline::sync_mode::lockstep}});
    o.pin = pick<runtime::pin_mode>(a.pin, "--pin", {{"auto", runtime::pin_mode::automatic}, {"on", runtime::pin_mode::on}, {"off", runtime::pin_mode::off}});
    o.format = pick<pipeline::frame_format>(a.format, "--format", {{"exr", pipeline::frame_format::exr}, {"png", pipeline::frame_format::png}, {"both", pipeline::frame_format::both}});
    o.compositor = pick<composite::strategy>(a.compositor, "--compositor", {{"auto", composite::strategy::automatic}, {"binary-swap", composite::strategy::binary_swap}, {"direct-send", composite::strategy::direct_send}});
    o.camera.azimuth_deg = a.azimuth;
    o.camera.elevation_deg = a.elevation;
    o.camera.distance = a.distance;
    o.camera.fov_deg = a.fov;
    o.camera.ortho = a.ortho;
    o.camera.orbit_deg_per_frame = a.orbit;
    parse_image(a.image, o.camera);
    o.background = parse_rgb(a.background);
    o.transfer_function = a.tf;
    if (!(a.step > 0 && a.step <= 64)) throw tvvr::error("--step: the sample distance must be in (0, 64] voxels");
    o.render.step_voxels = a.step;
    o.render.shaded = pick<bool>(a.shading, "--shading", {{"on", true}, {"off", false}});
    if (!(a.ert > 0 && a.ert <= 1)) throw tvvr::error("--ert: the termination opacity must be in (0, 1]");
    o.render.ert = a.ert;
    o.range = raw.range;
    o.write_frames = !a.no_output;
    o.out_dir = a.out;
    o.catch_signals = true;
    o.skip_unreadable_steps = pick<bool>(a.on_error, "--on-error", {{"stop", false}, {"skip", true}});

    const series s = open_series(a.inputs, raw);
    if (a.resume) {
        if (a.no_output) throw tvvr::error("--resume needs frames: it cannot go with --no-output");
        int kept = 0;
        for (int i = 0; i < s.size(); ++i) {
            auto valid = [&](output::format f) {
                return output::is_valid_frame(std::filesystem::path(a.out) / output::frame_name(i, f));
            };
            const bool done = (o.format == pipeline::frame_format::png || valid(output::format::exr)) &&
                              (o.format == pipeline::frame_format::exr || valid(output::format::png));
            if (done) {
                ++kept;
            } else {
                o.steps.push_back(i);
            }
        }
        if (!a.quiet) std::printf("tvvr: --resume: %d of %d frames are there and valid; rendering %zu\n", kept, s.size(), o.steps.size());
        if (o.steps.empty()) return 0;
    }
    double calibration_s = 0;
    if (auto_l) {
        const pipeline::partition_choice choice = pipeline::choose_partitions(s, o, criterion);
        o.partitions = choice.L;
        calibration_s = choice.calibration_s;
        if (!a.quiet)
            std::printf("tvvr: -L auto: %s (calibrated on %d steps per group size in %.2f s)\n", choice.why.c_str(),
                        choice.calibration_steps, choice.calibration_s);
    }
    progress prog;
    prog.on = !a.quiet && isatty(STDERR_FILENO);
    prog.P = o.processors;
    prog.L = o.partitions;
    o.on_frame = [&prog](int done, int total) { prog(done, total); };

    const pipeline::result r = pipeline::run_animation(s, o);
    if (!a.quiet && !r.placement_note.empty()) std::fprintf(stderr, "tvvr: %s\n", r.placement_note.c_str());

    std::uint64_t nonfinite = 0;
    for (const auto& n : r.log.nodes) nonfinite += n.nonfinite_voxels;
    if (nonfinite > 0)  // a warning, not an error: the frames are made, with those voxels clear
        std::fprintf(stderr, "tvvr: warning: %s: %llu voxels were NaN or infinite (over %zu frames); they are rendered transparent\n",
                     dataset_label.c_str(), static_cast<unsigned long long>(nonfinite), r.log.frames.size());
    {
        // Nothing clips silently: the steps whose voxels fall outside the range, and how many.
        std::uint64_t clipped = 0, seen = 0;
        std::string steps;
        int listed = 0, with = 0;
        for (const auto& f : r.log.frames) {
            if (std::isnan(f.clipped)) continue;
            seen += static_cast<std::uint64_t>(s.dims.count());
            if (f.clipped <= 0) continue;
            clipped += static_cast<std::uint64_t>(f.clipped);
            ++with;
            if (listed++ < 8) steps += (steps.empty() ? "" : ", ") + std::to_string(f.step);
        }
        if (with > 8) steps += " and " + std::to_string(with - 8) + " more";
        if (clipped > 0)
            std::fprintf(stderr, "tvvr: warning: %s: %.3g%% of the voxels (%llu) lie outside the range %g .. %g (from %s) and "
                         "were clipped to its ends, in steps %s\n",
                         dataset_label.c_str(), 100.0 * static_cast<double>(clipped) / static_cast<double>(seen),
                         static_cast<unsigned long long>(clipped), r.range.range.lo, r.range.range.hi,
                         range_source_name(r.range.source), steps.c_str());
    }
    // The CSVs hold exactly the frames that appeared, also when the run failed or was stopped.
    if (!a.metrics.empty()) metrics::write_frames_csv(a.metrics, r.log);
    const bool complete = !r.log.frames.empty();
    metrics::derived d;
    if (complete) d = metrics::derive(r.log);
    if (!a.summary.empty() && complete) {
        char img[32];
        std::snprintf(img, sizeof img, "%dx%d", o.camera.width, o.camera.height);
        metrics::append_summary_csv(a.summary,
                                    {{"P", std::to_string(o.processors)},
                                     {"L", std::to_string(o.partitions)},
                                     {"K", std::to_string(o.readahead)},
                                     {"image", img},
                                     {"distribution", pipeline::distribution_name(o.dist)},
                                     {"sync", pipeline::sync_name(o.sync)},
                                     {"compositor", a.compositor},
                                     {"io", io::backend_name(r.backend)},
                                     {"bandwidth_mbps", metrics::csv::format(o.io.bandwidth_mbps)},
                                     {"direct", o.io.direct ? "1" : "0"},
                                     {"pinned", r.pinned ? "1" : "0"},
                                     {"partitions", auto_l ? "auto" : "fixed"},
                                     {"calibration_s", metrics::csv::format(calibration_s)},
                                     {"dataset", dataset_label},
                                     {"cores", std::to_string(cores())}},
                                    d);
    }
    if (!a.quiet) {
        if (r.signal) std::fprintf(stderr, "tvvr: stopped by signal %d: frames in flight were dropped\n", r.signal);
        if (complete) {
            std::printf("tvvr: %d frames of %s (%lldx%lldx%lld %s)%s%s\n", d.frames, dataset_label.c_str(),
                        static_cast<long long>(s.dims.x), static_cast<long long>(s.dims.y), static_cast<long long>(s.dims.z),
                        std::string(scalar_name(s.type)).c_str(), o.write_frames ? " in " : "",
                        o.write_frames ? (a.out + "/ (" + a.format + ")").c_str() : " (no output)");
            std::string from = range_source_name(r.range.source);
            if (r.range.source == range_source::scan)
                from = "a scan of all " + std::to_string(r.range.scanned.size()) + " steps, in the start-up latency";
            std::printf("  range %g .. %g (from %s)\n", r.range.range.lo, r.range.range.hi, from.c_str());
            std::printf("  P=%d L=%d K=%d  distribution=%s sync=%s io=%s%s\n", o.processors, o.partitions, o.readahead,
                        pipeline::distribution_name(o.dist), pipeline::sync_name(o.sync), io::backend_name(r.backend),
                        r.pinned ? " pinned" : "");
            std::printf("  start-up latency %.3f s, overall %.3f s, inter-frame %.4f s (largest gap %.4f s)\n",
                        d.startup_latency_s, d.overall_s, d.interframe_s, d.gap_max_s);
            if (auto_l)
                std::printf("  with the calibration: overall %.3f s (calibration %.3f s)\n", d.overall_s + calibration_s,
                            calibration_s);
            std::printf("  per step: t_io %.4f s, t_or %.4f s; node utilisation %.0f%%, host I/O %.0f%%\n", d.t_io_mean_s,
                        d.t_or_mean_s, 100 * d.node_utilisation, 100 * d.io_utilisation);
        }
    }
    for (const auto& [step, why] : r.skipped) std::fprintf(stderr, "tvvr: skipped step %d: %s\n", step, why.c_str());
    if (r.error) std::rethrow_exception(r.error);  // main prints it as one line
    return r.signal ? 128 + r.signal : 0;
}

}  // namespace tvvr::app
