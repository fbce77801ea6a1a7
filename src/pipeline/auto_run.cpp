// -L auto: stretches of the run at one L each; the first stretches are the calibration, the costs
// they measure choose the L of the next stretch, and the cache keeps them for the next run.
#include "pipeline/auto_run.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>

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

// The stretches' results as one run: times shifted to the first stretch's clock, node busy
// times added up node by node.
struct merged {
    result all;
    clock::time_point t0{};
    bool any = false;

    void add(result&& r) {
        if (!any) {
            t0 = r.t0;
            all.range = r.range;
            all.backend = r.backend;
            all.placement_note = r.placement_note;
            all.pinned = r.pinned;
            all.log.frames_written = r.log.frames_written;
            any = true;
        }
        const double off = std::chrono::duration<double>(r.t0 - t0).count();
        for (auto f : r.log.frames) {
            for (double* t : {&f.read_start, &f.read_end, &f.distributed, &f.init_end, &f.raycast_end, &f.composite_end,
                              &f.assembled, &f.written})
                *t += off;  // NaN stays NaN
            all.log.frames.push_back(f);
        }
        if (all.log.nodes.empty()) {
            all.log.nodes = r.log.nodes;
        } else {
            for (const auto& n : r.log.nodes)
                for (auto& m : all.log.nodes)
                    if (m.node == n.node) {
                        for (std::size_t i = 0; i < m.busy.size(); ++i) m.busy[i] += n.busy[i];
                        m.nonfinite_voxels += n.nonfinite_voxels;
                        m.group = n.group;
                    }
        }
        all.log.host_io_busy += r.log.host_io_busy;
        all.pinned = all.pinned && r.pinned;
        all.max_frames_in_flight = std::max(all.max_frames_in_flight, r.max_frames_in_flight);
        all.frames_in_flight_bound = std::max(all.frames_in_flight_bound, r.frames_in_flight_bound);
        all.composite_bytes += r.composite_bytes;
        if (r.signal) all.signal = r.signal;
        for (auto& sk : r.skipped) all.skipped.push_back(std::move(sk));
        if (r.error) all.error = r.error;
    }
};

// What one stretch measured of its group size: its costs, the first step's extra time, the set-up.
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

model::cache_key cache_key_of(const series& s, const options& o) {
    char dims[64], image[32];
    std::snprintf(dims, sizeof dims, "%lldx%lldx%lld", static_cast<long long>(s.dims.x), static_cast<long long>(s.dims.y),
                  static_cast<long long>(s.dims.z));
    std::snprintf(image, sizeof image, "%dx%d", o.camera.width, o.camera.height);
    return {{"machine", model::machine_id()},
            {"P", std::to_string(o.processors)},
            {"dims", dims},
            {"type", std::string(scalar_name(s.type))},
            {"image", image},
            {"step", fmt(o.render.step_voxels)},
            {"shading", o.render.shaded ? "on" : "off"},
            {"ert", fmt(o.render.ert)},
            {"transfer_function", o.transfer_function.preset_or_path},
            {"distribution", distribution_name(o.dist)},
            {"sync", sync_name(o.sync)},
            {"compositor", std::to_string(static_cast<int>(o.compositor))},
            {"io", std::to_string(static_cast<int>(o.io.backend)) + (o.io.direct ? " direct" : "") + " " +
                       fmt(o.io.bandwidth_mbps) + " MB/s"}};
}

auto_result animate_auto(const series& s, const options& o, const auto_settings& set, const progress_fn& on_frame,
                         const run_hooks& hooks) {
    check_options(o, false);  // bad options fail here, before the first stretch (L is chosen here)
    if (s.size() == 0) throw tvvr::error("the series has no steps");
    std::vector<int> frames = o.steps;
    if (frames.empty())
        for (int i = 0; i < s.size(); ++i) frames.push_back(i);
    const int N = static_cast<int>(frames.size());
    const int P = o.processors;

    std::vector<int> Ls = divisors(P);
    if (o.dist == distribution::direct && s.bricked) {
        // A bricked store serves one group size: the L it was converted for is the only one.
        const int gs = s.bricked->decomp.size();
        if (gs >= 1 && P % gs == 0) Ls = {P / gs};
    }

    auto_result out;
    merged run;
    int done = 0;
    // One stretch: frames [done, done + n) at L with read-ahead K, as a complete run.
    std::optional<resolved_range> first_range;  // the first stretch's range: later ones do not scan again
    auto stretch = [&](int L, int K, int n) -> metrics::run_log {
        options r = o;
        r.known_range = first_range;
        r.partitions = L;
        r.readahead = K;
        r.steps.assign(frames.begin() + done, frames.begin() + done + n);
        const int base = done;
        progress_fn progress;
        if (on_frame) progress = [&on_frame, base, N](int d, int) { on_frame(base + d, N); };
        const run_plan plan = make_plan(s, r);
        if (!first_range) first_range = plan.range;
        result res = run_animation(plan, progress, hooks);
        metrics::run_log log = res.log;
        done += n;
        run.add(std::move(res));
        return log;
    };
    auto stopped = [&] { return run.all.error || run.all.signal; };

    model::cached_calibration known;  // what the cache held and this run measured
    bool have = false;
    const model::cache_key key = cache_key_of(s, o);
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

    std::vector<measured> ran;  // every stretch's measurement, for the cache
    if (!have) {
        // The calibration: each L in turn, `k` frames per group, at most a third of the run.
        int sum = 0;
        for (int L : Ls) sum += L;
        const int k = std::clamp(N / (3 * sum), 2, std::max(2, set.calibration_steps));
        const auto t = clock::now();
        std::vector<double> setups;
        for (int L : Ls) {
            if (done >= N || stopped()) break;
            const int n = std::min(k * L, N - done);
            const metrics::run_log log = stretch(L, 0, n);
            if (stopped()) break;
            if (log.frames.empty()) continue;  // every step skipped (--on-error skip)
            ran.push_back(measure(log, P / L));
            known.cal.set(P / L, ran.back().cost);
            known.cold_s[P / L] = ran.back().cold_s;
            setups.push_back(ran.back().setup_s);
        }
        out.calibration_frames = done;
        out.calibration_s = std::chrono::duration<double>(clock::now() - t).count();
        if (!setups.empty()) {
            std::sort(setups.begin(), setups.end());
            known.setup_s = setups[setups.size() / 2];
        }
    }

    // The model the decisions use: the calibration, drifted by what the run measures.
    model::calibration model_cal = known.cal;
    auto predicted = [&](int remaining) {
        model::sweep sw = predict_pipeline(model_cal, o, remaining);
        for (auto& r : sw.rows) {
            const double cold = known.cold_s.count(r.group_size) ? known.cold_s.at(r.group_size) : 0.0;
            r.overall_s += cold + known.setup_s;
            r.startup_s += cold + known.setup_s;
        }
        // Only partitionings this run may take (direct: the store's).
        std::erase_if(sw.rows, [&](const model::prediction& r) { return std::find(Ls.begin(), Ls.end(), r.L) == Ls.end(); });
        return sw;
    };

    int L = Ls.back();
    if (done < N && !stopped()) {
        const model::sweep sw = predicted(N - done);
        if (!sw.rows.empty()) {
            const model::prediction& best = model::choose(sw.rows, set.criterion);
            L = best.L;
            char why[256];
            std::snprintf(why, sizeof why,
                          "L = %d (groups of %d) minimises the predicted %s time of the %d frames left: %.3f s overall, "
                          "%.3f s start-up, %.4f s between frames",
                          best.L, best.group_size, std::string(model::criterion_name(set.criterion)).c_str(), N - done,
                          best.overall_s, best.startup_s, best.interframe_s);
            out.why = why;
        }
    }
    out.initial_L = L;

    // The rest, in stretches: a few, so that the run can move when the machine changes, and long,
    // because each is a restart of the pipeline (it drains, and its first step is cold).
    const int rest = N - done;
    const int length = std::max(16 * L, (rest + 2) / 3);
    int stretches = 0;
    while (done < N && !stopped()) {
        if (set.force_partitions && stretches++ > 0) {
            const int forced = set.force_partitions(done, L);
            if (forced > 0 && forced != L) {
                if (P % forced != 0) throw tvvr::error("force_partitions: L = " + std::to_string(forced) + " does not divide P");
                out.changes.push_back({done, L, forced, "forced by the test hook"});
                L = forced;
            }
        }
        int n = std::min(length, N - done);
        if (N - done - n < std::max(8 * L, length / 2)) n = N - done;  // no short last stretch
        if (set.force_partitions) n = std::min(n, std::max(1, 4 * L));   // the hook sees many boundaries
        const metrics::run_log log = stretch(L, o.readahead, n);
        if (stopped() || done >= N) {
            if (!stopped() && log.frames.size() >= 2) ran.push_back(measure(log, P / L));
            break;
        }
        // What this stretch measured against what the model said for its group size; the other
        // sizes drift by the same factors (the disk's for reads, the cores' for rendering).
        const int p = P / L;
        if (log.frames.size() < 2) continue;
        const measured m = measure(log, p);
        ran.push_back(m);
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
        if (set.force_partitions) continue;
        const model::sweep sw = predicted(N - done);
        const model::prediction* cur = row_of(sw, L);
        if (!cur || sw.rows.empty()) continue;
        const model::prediction& best = model::choose(sw.rows, set.criterion);
        if (best.L == L) continue;
        auto value = [&](const model::prediction& r) {
            return set.criterion == model::criterion::overall   ? r.overall_s
                   : set.criterion == model::criterion::startup ? r.startup_s
                                                                : r.interframe_s;
        };
        // Hysteresis: the new L must win by a margin, so that noise does not make the run flap.
        if (!(value(best) < (1.0 - set.hysteresis) * value(*cur))) continue;
        char why[256];
        std::snprintf(why, sizeof why,
                      "measured t_g %.4f s, t_read %.4f s at groups of %d (the model had %.4f, %.4f): L = %d predicted "
                      "%.3f s for the %d frames left, L = %d %.3f s",
                      g1, read1, p, g0, read0, best.L, value(best), N - done, L, value(*cur));
        out.changes.push_back({done, L, best.L, why});
        L = best.L;
    }

    // Remember what was measured (never the drifted guesses of the sizes that did not run).
    if (!set.cache.empty() && !ran.empty() && !stopped()) {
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
    out.run = std::move(run.all);
    std::sort(out.run.log.frames.begin(), out.run.log.frames.end(),
              [](const auto& a, const auto& b) { return a.step < b.step; });
    return out;
}

}  // namespace tvvr::pipeline
