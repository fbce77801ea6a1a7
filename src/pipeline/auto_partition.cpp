// Calibration runs are real runs of this pipeline on this machine; nothing is assumed.
#include "pipeline/auto_partition.hpp"

#include <algorithm>
#include <chrono>
#include <cstdio>

#include "common/divisors.hpp"
#include "common/error.hpp"
#include "pipeline/animator.hpp"
#include "pipeline/plan.hpp"

namespace tvvr::pipeline {

int group_queue(distribution d) { return d == distribution::slices ? 0 : 1; }
int group_queue(const options& o) { return group_queue(o.flow.dist); }

model::sweep predict_pipeline(const model::calibration& cal, const options& o, int N) {
    return model::simulate_all_queued(cal, o.flow.processors, N, o.io.readahead, group_queue(o));
}

model::sweep predict_pipeline(const model::calibration& cal, const flow_settings& f, int readahead, const std::vector<int>& reads) {
    if (std::all_of(reads.begin(), reads.end(), [](int r) { return r == 1; }))
        return model::simulate_all_queued(cal, f.processors, static_cast<int>(reads.size()), readahead, group_queue(f.dist));
    return model::simulate_all_queued(cal, f.processors, reads, readahead, group_queue(f.dist));
}

model::sweep predict_pipeline(const model::calibration& cal, const options& o, const std::vector<int>& reads) {
    return predict_pipeline(cal, o.flow, o.io.readahead, reads);
}

namespace {

// The reads of each frame of `frames`, in order: a frame reads the steps it shows that no
// earlier one read.
template <class Frames>
std::vector<int> reads_of(const Frames& frames) {
    std::vector<int> reads;
    int held = -1;  // the last step read
    for (const frame_point& p : frames) {
        const int last = p.blends() ? p.step1 : p.step0;
        const int n = (p.step0 > held ? 1 : 0) + (p.blends() && p.step1 > held ? 1 : 0);
        held = std::max(held, last);
        reads.push_back(n);
    }
    return reads;
}

}  // namespace

std::vector<int> run_reads(const series& s, const options& o) {
    const timeline line = make_timeline(s, o.steps, o.frames, o.interpolation);
    if (o.only_frames.empty()) return reads_of(line.frames);
    std::vector<frame_point> frames;
    for (int n : o.only_frames) frames.push_back(line.frames.at(static_cast<std::size_t>(n)));
    return reads_of(frames);
}

std::vector<int> run_reads(const run_plan& plan) { return reads_of(plan.points); }

partition_choice choose_partitions(const series& s, const options& o, model::criterion c, int steps) {
    const auto t0 = std::chrono::steady_clock::now();
    {  // bad options fail here, before a calibration run (L is chosen here)
        options any_L = o;
        any_L.flow.partitions = 0;
        check_options(any_L);
    }
    partition_choice out;
    const int n = o.only_frames.empty() ? make_timeline(s, o.steps, o.frames, o.interpolation).size()
                                        : static_cast<int>(o.only_frames.size());
    out.calibration_steps = std::min(n, steps);

    std::vector<std::pair<int, metrics::run_log>> runs;
    std::vector<double> setup;
    for (int L : divisors(o.flow.processors)) {
        const int p = o.flow.processors / L;
        options probe = o;
        probe.flow.partitions = L;
        probe.io.readahead = 0;
        probe.output.write_frames = false;
        probe.catch_signals = false;
        if (o.flow.dist == distribution::direct) probe.flow.dist = distribution::bricks;  // the store is bricked for P/L only
        // All P nodes, as L groups of p, `steps` steps each: the steps after each group's first
        // are warm (bricks reused, pages touched), and the groups contend for the cores, memory
        // and host as they will in the run (2 nodes on this 2-core machine ray-cast 1.6x slower
        // each than one alone). model::calibrate_pipelined reads each group's steps from when the
        // group took them, so waiting in an inbox does not count. (The paper's one-step
        // one-partition runs measured every step cold and alone: 2x the warm t_or at 64^3 here.)
        probe.only_frames.clear();
        for (int i = 0; i < std::min(n, steps * L); ++i)
            probe.only_frames.push_back(o.only_frames.empty() ? i : o.only_frames[static_cast<std::size_t>(i)]);
        runs.emplace_back(p, animate(s, probe).log);
        // With --on-error skip every calibration step may have been skipped: nothing measured,
        // and nothing to choose L from (this read frames.front() of an empty log: SIGSEGV).
        if (runs.back().second.frames.empty())
            throw error("-L auto: none of the " + std::to_string(probe.only_frames.size()) +
                        " calibration steps could be read (--on-error skip skipped them all); give -L explicitly");
        setup.push_back(runs.back().second.frames.front().read_start);
    }
    out.cal = model::calibrate_pipelined(runs);
    std::sort(setup.begin(), setup.end());
    out.setup_s = setup[setup.size() / 2];
    for (const auto& [p, log] : runs) {
        const auto& f = log.frames.front();
        out.cold_s[p] = std::max(0.0, metrics::appears(f, log) - f.read_start - out.cal.at(p).t_or);
    }
    out.predicted = predict_pipeline(out.cal, o, run_reads(s, o));
    // Every run starts cold, and the first step's extra time delays everything behind it.
    for (auto& r : out.predicted.rows) {
        r.overall_s += out.cold_s[r.group_size];
        r.startup_s += out.cold_s[r.group_size];
    }
    const model::prediction& best = model::choose(out.predicted.rows, c);
    out.L = best.L;
    out.calibration_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    char why[256];
    std::snprintf(why, sizeof why, "L = %d (groups of %d) minimises the predicted %s time: %.3f s overall, %.3f s start-up, %.4f s between frames",
                  best.L, best.group_size, std::string(model::criterion_name(c)).c_str(), best.overall_s, best.startup_s,
                  best.interframe_s);
    out.why = why;
    return out;
}

}  // namespace tvvr::pipeline
