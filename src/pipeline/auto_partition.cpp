// Calibration runs are real runs of this pipeline on this machine; nothing is assumed.
#include "pipeline/auto_partition.hpp"

#include <chrono>
#include <cstdio>

#include "pipeline/animator.hpp"

namespace tvvr::pipeline {

partition_choice choose_partitions(const series& s, const options& o, model::criterion c, int steps) {
    const auto t0 = std::chrono::steady_clock::now();
    partition_choice out;
    const int n = o.steps.empty() ? s.size() : static_cast<int>(o.steps.size());
    std::vector<int> first;
    for (int i = 0; i < std::min(n, steps); ++i) first.push_back(o.steps.empty() ? i : o.steps[static_cast<std::size_t>(i)]);
    out.calibration_steps = static_cast<int>(first.size());

    std::vector<std::pair<int, metrics::run_log>> runs;
    for (int L : model::valid_partitions(o.processors)) {
        const int p = o.processors / L;
        options probe = o;
        probe.processors = p;
        probe.partitions = 1;
        probe.readahead = 0;
        probe.write_frames = false;
        probe.on_frame = nullptr;
        probe.on_image = nullptr;
        probe.catch_signals = false;
        probe.inject_failure_at = -1;
        if (o.dist == distribution::direct) probe.dist = distribution::bricks;  // the store is bricked for P/L only
        // One step per run: t_or(p) is then the time of one volume alone, as in the paper's
        // one-partition timeline (Fig. 1). Several steps in one run would overlap the next read
        // with the current render and count the wait in a queue as part of t_or.
        for (int step : first) {
            probe.steps = {step};
            runs.emplace_back(p, animate(s, probe).log);
        }
    }
    out.cal = model::calibrate(runs);
    out.predicted = model::simulate_all(out.cal, o.processors, n, o.readahead);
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
