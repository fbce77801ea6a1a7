// Derivation of start-up latency, overall time, inter-frame delay, gaps and utilisation.
#include "metrics/metrics.hpp"

#include <algorithm>
#include <cmath>
#include <string>

#include "common/error.hpp"

namespace tvvr::metrics {

std::string_view stage_name(stage s) {
    switch (s) {
        case stage::receive: return "receive";
        case stage::init: return "init";
        case stage::raycast: return "raycast";
        case stage::composite: return "composite";
        case stage::deliver: return "deliver";
        case stage::decode: return "decode";
        case stage::count_: break;
    }
    return "?";
}

double appears(const frame_record& f, const run_log& log) {
    return log.frames_written ? f.written : f.assembled;
}

derived derive(const run_log& log) {
    if (log.frames.empty()) throw error("metrics: the run log holds no frames");
    derived d;
    d.frames = static_cast<int>(log.frames.size());

    std::vector<double> times;
    times.reserve(log.frames.size());
    double io_sum = 0;
    double wait_sum = 0;
    double or_sum = 0;
    for (const auto& f : log.frames) {
        const double t = appears(f, log);
        if (!std::isfinite(t))
            throw error("metrics: frame of step " + std::to_string(f.step) + " never appeared (" +
                        (log.frames_written ? "written" : "assembled") + " is not set)");
        times.push_back(t);
        io_sum += f.read_end - f.read_start;
        wait_sum += f.distributed - f.read_end;
        or_sum += t - f.read_start;
    }
    // Gaps are between consecutive appearances, whatever order the steps finished in.
    std::sort(times.begin(), times.end());
    const double n = static_cast<double>(times.size());
    d.startup_latency_s = times.front();
    d.overall_s = times.back();
    d.t_io_mean_s = io_sum / n;
    d.t_wait_mean_s = wait_sum / n;
    d.t_or_mean_s = or_sum / n;
    if (times.size() > 1) {
        d.interframe_s = (d.overall_s - d.startup_latency_s) / (n - 1);
        double sq = 0;
        for (std::size_t i = 1; i < times.size(); ++i) {
            const double gap = times[i] - times[i - 1];
            d.gap_max_s = std::max(d.gap_max_s, gap);
            sq += (gap - d.interframe_s) * (gap - d.interframe_s);
        }
        // The mean gap is the inter-frame delay itself, so the spread is taken around it.
        d.gap_spread_s = std::sqrt(sq / (n - 1));
    }

    double busy = 0;
    for (const auto& node : log.nodes)
        for (double b : node.busy) busy += b;
    if (d.overall_s > 0) {
        if (!log.nodes.empty())
            d.node_utilisation = busy / (static_cast<double>(log.nodes.size()) * d.overall_s);
        d.io_utilisation = log.host_io_busy / d.overall_s;
    }
    return d;
}

}  // namespace tvvr::metrics
