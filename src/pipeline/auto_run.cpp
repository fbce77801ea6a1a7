// -L auto: one pipeline that regroups between frames; its first frames are the calibration (each L
// in turn), the costs they measure choose L, checks during the run move it, the cache keeps them.
#include "pipeline/auto_run.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <map>

#include "common/divisors.hpp"
#include "common/error.hpp"
#include "pipeline/auto_partition.hpp"

namespace tvvr::pipeline {

namespace {

using clock = std::chrono::steady_clock;

std::string fmt(double v) {
    char b[32];
    std::snprintf(b, sizeof b, "%g", v);
    return b;
}

// What one stretch of frames measured of its group size: its costs, its first step's extra time.
struct measured {
    int group_size = 0;
    model::step_cost cost;
    double cold_s = 0, setup_s = 0;
};

measured measure(const metrics::run_log& log, int group_size) {
    measured m;
    m.group_size = group_size;
    m.cost = model::calibrate_pipelined({{group_size, log}}).at(group_size);
    const auto first = std::min_element(log.frames.begin(), log.frames.end(),
                                        [](const auto& a, const auto& b) { return a.read_start < b.read_start; });
    m.setup_s = first->read_start;
    m.cold_s = std::max(0.0, metrics::appears(*first, log) - first->read_start - m.cost.t_or);
    return m;
}

const model::prediction* row_of(const model::sweep& s, int L) {
    for (const auto& r : s.rows)
        if (r.L == L) return &r;
    return nullptr;
}

}  // namespace

model::cache_key cache_key_of(const run_plan& plan) {
    const series& s = *plan.input;
    const camera_params& cam = plan.view.camera;
    const render::render_options& ro = plan.view.render;
    char dims[64], image[32];
    std::snprintf(dims, sizeof dims, "%lldx%lldx%lld", static_cast<long long>(s.dims.x), static_cast<long long>(s.dims.y),
                  static_cast<long long>(s.dims.z));
    std::snprintf(image, sizeof image, "%dx%d", cam.width, cam.height);
    return {{"machine", model::machine_id()},
            {"P", std::to_string(plan.flow.processors)},
            {"dims", dims},
            {"type", std::string(scalar_name(s.type))},
            {"image", image},
            {"step", fmt(ro.step_voxels)},
            {"shading", ro.shaded ? "on" : "off"},
            {"sampling", std::string(name_in(render::sampling_names, render::sampling_of(ro)))},
            {"ert", fmt(ro.ert)},
            {"transfer_function", plan.view.transfer_function.preset_or_path},
            {"distribution", distribution_name(plan.flow.dist)},
            {"sync", sync_name(plan.flow.sync)},
            {"compositor", std::to_string(static_cast<int>(plan.flow.compositor))},
            {"io", std::to_string(static_cast<int>(plan.io.backend)) + (plan.io.direct ? " direct" : "") + " " +
                       fmt(plan.io.bandwidth_mbps) + " MB/s"}};
}

auto_result animate_auto(const run_plan& plan, const auto_hooks& ah, const progress_fn& on_frame, const run_hooks& hooks,
                         const appear_fn& on_appear) {
    const regroup_settings& set = plan.flow.regroup;
    const int N = plan.frames();
    const int P = plan.flow.processors;
    std::map<int, int> position;  // timeline frame number -> position in the run
    for (int f = 0; f < N; ++f) position[plan.point(f).number] = f;
    const std::vector<int>& Ls = plan.flow.allowed_L;  // every divisor of P (direct: the store's one)

    auto_result out;
    model::cached_calibration known;  // what the cache held and this run measured
    bool have = false;
    const model::cache_key key = cache_key_of(plan);
    if (!set.cache.empty()) {
        out.cache_file = model::cache_file(set.cache, key);
        if (!set.recalibrate) {
            const std::int64_t now = std::chrono::duration_cast<std::chrono::seconds>(
                                         std::chrono::system_clock::now().time_since_epoch()).count();
            auto got = model::load_cached(set.cache, key, now, set.cache_max_age_s);
            out.cache = got.status;
            out.cache_warning = got.warning;
            if (got.entry) {
                known = std::move(*got.entry);
                have = std::all_of(Ls.begin(), Ls.end(), [&](int L) { return known.cal.has(P / L); });
                if (!have) {
                    out.cache = model::cache_status::foreign;
                    out.cache_warning = out.cache_file.string() + ": lacks a group size of P = " + std::to_string(P) +
                                        "; ignoring the cached calibration";
                }
            }
        }
    }

    // The model the decisions use: the calibration, drifted by what the run measures.
    model::calibration model_cal = known.cal;
    // Every L predicted for the `remaining` frames; `current` (0: none, the run has not started)
    // is warm, every other L pays a cold first step per group (fresh bricks of another size, and
    // the frames of the old partitioning still draining).
    const std::vector<int> reads = run_reads(plan);  // by position: steps read and frames rendered apart
    auto predicted = [&](int remaining, int current) {
        const std::vector<int> left(reads.end() - std::min<std::ptrdiff_t>(remaining, static_cast<std::ptrdiff_t>(reads.size())),
                                    reads.end());
        model::sweep sw = predict_pipeline(model_cal, plan.flow, plan.io.readahead, left);
        for (auto& r : sw.rows) {
            double extra = current == 0 ? known.setup_s : 0.0;
            if (r.L != current) extra += known.cold_s.count(r.group_size) ? known.cold_s.at(r.group_size) : 0.0;
            r.overall_s += extra;
            r.startup_s += extra;
        }
        // Only partitionings this run may take (direct: the store's).
        std::erase_if(sw.rows, [&](const model::prediction& r) { return std::find(Ls.begin(), Ls.end(), r.L) == Ls.end(); });
        return sw;
    };
    auto value = [&](const model::prediction& r) {
        return set.criterion == model::criterion::overall   ? r.overall_s
               : set.criterion == model::criterion::startup ? r.startup_s
                                                            : r.interframe_s;
    };
    auto first_choice = [&](int remaining, int current) {
        const model::sweep sw = predicted(remaining, current);
        if (sw.rows.empty()) return current == 0 ? Ls.back() : current;
        const model::prediction& best = model::choose(sw.rows, set.criterion);
        char why[256];
        std::snprintf(why, sizeof why,
                      "L = %d (groups of %d) minimises the predicted %s time of the %d frames left: %.3f s overall, "
                      "%.3f s start-up, %.4f s between frames",
                      best.L, best.group_size, std::string(model::criterion_name(set.criterion)).c_str(), remaining,
                      best.overall_s, best.startup_s, best.interframe_s);
        out.why = why;
        return best.L;
    };

    // The calibration (without a usable cache): each L in turn, `k` frames per group, at most a
    // third of the run; they are frames of the run, rendered under that L inside the one pipeline.
    // The most groups first: their one-node groups hold the largest bricks, and each later L's
    // smaller bricks fit in the memory the nodes keep (render::init_brick reuses it), so only the
    // run's first frames page-fault. Ascending, every change of L grew the bricks: at P = 4 a
    // first run was 6% slower than a cached one on 32 steps.
    struct segment {
        int L, begin, end;
    };
    std::vector<segment> calibration;
    if (!have) {
        int sum = 0;
        for (int L : Ls) sum += L;
        const int k = std::clamp(N / (3 * sum), 2, std::max(2, set.calibration_steps));
        int f = 0;
        for (auto it = Ls.rbegin(); it != Ls.rend(); ++it) {
            const int L = *it;
            if (f >= N) break;
            const int n = std::min(k * L, N - f);
            calibration.push_back({L, f, f + n});
            f += n;
        }
    }
    const int calibration_end = calibration.empty() ? 0 : calibration.back().end;

    // The log of the frames that appeared with positions in [begin, end) under L.
    auto frames_of = [&](const std::vector<metrics::frame_record>& appeared, int begin, int end, int L) {
        metrics::run_log log;
        log.frames_written = plan.output.write_frames;
        for (const auto& f : appeared) {
            const int at = position.at(f.frame);
            if (at >= begin && at < end && f.partitions == L) log.frames.push_back(f);
        }
        return log;
    };

    std::vector<measured> ran;  // every stretch's measurement, for the cache
    int L = have ? first_choice(N, 0) : calibration.front().L;
    out.initial_L = L;
    bool decided = have;       // the calibration is over and L was chosen from it
    int window = 0;            // the frame where the current stretch of measurement began
    int pending = 0, seen = 0;  // a better L the last check predicted, and at how many checks in a row
    const int rest = N - calibration_end;
    const int interval = std::max(8 * Ls.back(), rest / 6);  // frames between two checks
    const int force_interval = 2;                            // (per group) with the test hook

    // Called by the host before it distributes each frame (run_plan::may_regroup).
    // `apply`: move to the choice (not with the test hook, which moves L itself).
    auto decide_after_calibration = [&](int f, const std::vector<metrics::frame_record>& appeared, bool apply) {
        // Decide once every calibration frame has appeared (at most the in-flight bound later).
        int missing = 0;
        for (const segment& c : calibration)
            missing += (c.end - c.begin) - static_cast<int>(frames_of(appeared, c.begin, c.end, c.L).frames.size());
        const int bound = plan.io.readahead + 1 + Ls.back() * 4;
        if (missing > 0 && f - calibration_end < bound + 2) return;
        std::vector<double> setups;
        double last = 0;
        for (const segment& c : calibration) {
            const metrics::run_log log = frames_of(appeared, c.begin, c.end, c.L);
            if (log.frames.empty()) continue;  // every step skipped (--on-error skip)
            ran.push_back(measure(log, P / c.L));
            known.cal.set(P / c.L, ran.back().cost);
            if (c.begin == 0) known.setup_s = ran.back().setup_s;  // only the run's first frames start cold
            known.cold_s[P / c.L] = ran.back().cold_s;
            for (const auto& r : log.frames) last = std::max(last, metrics::appears(r, log));
        }
        model_cal = known.cal;
        decided = true;
        out.calibration_frames = f;
        out.calibration_s = last;
        if (!apply) return;
        window = f;
        if (!std::all_of(Ls.begin(), Ls.end(), [&](int l) { return model_cal.has(P / l); })) return;
        const int chosen = first_choice(N - f, L);
        out.initial_L = chosen;
        if (chosen != L) {
            out.changes.push_back({f, L, chosen, "the calibration's choice"});
            L = chosen;
        }
    };

    // The costs measured since `window` replace the model's for the current group size; the
    // other sizes drift by the same factors (the disk's for reads, the cores' for rendering).
    auto check = [&](int f, const std::vector<metrics::frame_record>& appeared) {
        const int p = P / L;
        const metrics::run_log log = frames_of(appeared, window, f, L);
        if (static_cast<int>(log.frames.size()) < 2 * L) return;  // too few yet: look again at the next frame
        window = f;
        const measured m = measure(log, p);
        ran.push_back(m);
        if (!model_cal.has(p)) return;
        const model::step_cost before = model_cal.at(p);
        const double g0 = before.t_or - before.t_io, g1 = m.cost.t_or - m.cost.t_io;
        const double read0 = std::isnan(before.t_read) ? before.t_io : before.t_read;
        const double read1 = std::isnan(m.cost.t_read) ? m.cost.t_io : m.cost.t_read;
        const double fg = g0 > 0 ? g1 / g0 : 1.0, fr = read0 > 0 ? read1 / read0 : 1.0;
        model::calibration next;
        for (const auto& [q, c] : model_cal.entries()) {
            if (q == p) {
                next.set(q, m.cost);
                continue;
            }
            const double rd = (std::isnan(c.t_read) ? c.t_io : c.t_read) * fr;
            const double io = rd + (c.t_io - (std::isnan(c.t_read) ? c.t_io : c.t_read));
            next.set(q, {io, io + (c.t_or - c.t_io) * fg, std::isnan(c.t_read) ? c.t_read : rd});
        }
        model_cal = next;
        const model::sweep sw = predicted(N - f, L);
        const model::prediction* cur = row_of(sw, L);
        if (!cur || sw.rows.empty()) return;
        const model::prediction& best = model::choose(sw.rows, set.criterion);
        // Hysteresis: the new L must win by a margin, at two checks in a row, so that noise (one
        // slow stretch, a neighbour's short burst) does not make the run flap.
        if (best.L == L || !(value(best) < (1.0 - set.hysteresis) * value(*cur))) {
            pending = seen = 0;
            return;
        }
        seen = best.L == pending ? seen + 1 : 1;
        pending = best.L;
        if (seen < set.confirmations) return;
        char why[320];
        std::snprintf(why, sizeof why,
                      "measured t_g %.4f s, t_read %.4f s at groups of %d (the model had %.4f, %.4f): L = %d predicted "
                      "%.3f s for the %d frames left, L = %d %.3f s (%d checks in a row)",
                      g1, read1, p, g0, read0, best.L, value(best), N - f, L, value(*cur), seen);
        out.changes.push_back({f, L, best.L, why});
        L = best.L;
        pending = seen = 0;
    };

    const regroup_fn regroup = [&](int f, int, const std::vector<metrics::frame_record>& appeared) -> int {
        if (!decided) {
            for (const segment& c : calibration)
                if (f >= c.begin && f < c.end) {
                    L = c.L;
                    return L;
                }
            if (ah.force_partitions && window < calibration_end) window = calibration_end;
            decide_after_calibration(f, appeared, !ah.force_partitions);
        }
        if (ah.force_partitions) {  // the test hook alone moves L, from the calibration's end on
            if (f - window >= force_interval * L) {
                window = f;
                const int forced = ah.force_partitions(f, L);
                if (forced > 0 && forced != L) {
                    if (std::find(Ls.begin(), Ls.end(), forced) == Ls.end())
                        throw tvvr::error("force_partitions: L = " + std::to_string(forced) + " is not a valid L");
                    out.changes.push_back({f, L, forced, "forced by the test hook"});
                    L = forced;
                }
            }
            return L;
        }
        if (decided && f - window >= interval) check(f, appeared);
        return L;
    };

    int reported = L;
    if (ah.on_partitions) ah.on_partitions(L);
    const regroup_fn told = [&](int f, int current, const std::vector<metrics::frame_record>& appeared) -> int {
        const int next = regroup(f, current, appeared);
        if (next != reported && ah.on_partitions) ah.on_partitions(next);
        reported = next;
        return next;
    };
    result res = run_animation(plan, on_frame, hooks, told, on_appear);
    const bool stopped = res.error || res.signal;
    if (!stopped && !decided) {
        // A run no longer than its calibration (and the wait for its frames): what it measured
        // still goes to the cache, and the L it ended with is its L.
        decide_after_calibration(N, res.log.frames, false);
        if (out.changes.empty()) out.initial_L = L;
    } else if (!stopped) {
        const metrics::run_log tail = frames_of(res.log.frames, window, N, L);
        if (tail.frames.size() >= 2) ran.push_back(measure(tail, P / L));
    }

    // Remember what was measured (never the drifted guesses of the sizes that did not run).
    if (!set.cache.empty() && !ran.empty() && !stopped) {
        model::cached_calibration fresh;
        for (const auto& m : ran) {
            fresh.cal.set(m.group_size, m.cost);
            fresh.cold_s[m.group_size] = m.cold_s;
        }
        fresh.setup_s = known.setup_s;
        fresh.written = std::chrono::duration_cast<std::chrono::seconds>(std::chrono::system_clock::now().time_since_epoch()).count();
        try {
            model::store_cached(set.cache, key, model::refreshed(known, fresh));
        } catch (const tvvr::error& e) {
            if (out.cache_warning.empty()) out.cache_warning = e.what();
        }
    }
    out.run = std::move(res);
    return out;
}

}  // namespace tvvr::pipeline
