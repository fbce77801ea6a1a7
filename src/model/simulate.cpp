// The simulator. Every resource is first-come first-served in step order and no step
// overtakes another on any resource, so each step's events follow from the resources'
// free times when the step arrives: the events are generated step by step, in time order per
// resource, without an event queue.
#include "model/simulate.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <string>
#include <vector>

#include "common/error.hpp"

namespace tvvr::model {

metrics::run_log simulate(const step_cost& c, int N, int L, int K) {
    if (N < 1 || L < 1 || K < 0)
        throw error("simulate: need N >= 1, L >= 1, K >= 0; got N = " + std::to_string(N) +
                    ", L = " + std::to_string(L) + ", K = " + std::to_string(K));
    // More buffers than steps are never used: step s takes buffer s mod K, free from the start.
    K = std::min(K, N);
    const double nan = std::numeric_limits<double>::quiet_NaN();
    if (K > 0 && std::isnan(c.t_read))
        throw error("simulate: read-ahead (K = " + std::to_string(K) +
                    ") needs t_read, the disk-read part of t_io");
    // Without read-ahead the split of t_io does not change the timeline; an unknown t_read
    // is taken as all of t_io (read_end = distributed).
    const double t_read = std::isnan(c.t_read) ? c.t_io : c.t_read;
    const double t_d = c.t_io - t_read;  // distribution
    const double t_g = c.t_or - t_read;  // the group's share after the read

    double disk_free = 0;
    double distributor_free = 0;
    std::vector<double> group_free(static_cast<std::size_t>(L), 0.0);
    std::vector<double> buffer_free(static_cast<std::size_t>(std::max(K, 1)), 0.0);

    metrics::run_log log;
    log.frames_written = true;
    log.host_io_busy = N * c.t_io;
    log.frames.reserve(static_cast<std::size_t>(N));
    for (int s = 0; s < N; ++s) {
        const auto g = static_cast<std::size_t>(s % L);
        metrics::frame_record f{s, s % L, 0, 0, 0, nan, nan, nan, 0, 0};
        if (K == 0) {
            // The paper: one operation from disk to the group's nodes.
            f.read_start = std::max({disk_free, distributor_free, group_free[g]});
            f.read_end = f.read_start + t_read;
            f.distributed = f.read_start + c.t_io;
            f.assembled = f.read_start + c.t_or;
        } else {
            auto& buffer = buffer_free[static_cast<std::size_t>(s % K)];
            f.read_start = std::max(disk_free, buffer);
            f.read_end = f.read_start + t_read;
            const double dist_start = std::max({f.read_end, distributor_free, group_free[g]});
            f.distributed = dist_start + t_d;
            f.assembled = dist_start + t_g;
            buffer = f.distributed;
        }
        f.written = f.assembled;
        disk_free = f.read_end;
        distributor_free = f.distributed;
        group_free[g] = f.assembled;
        log.frames.push_back(f);
    }
    return log;
}

metrics::run_log simulate_queued(const step_cost& c, int N, int L, int K, int queue) {
    if (N < 1 || L < 1 || K < 0 || queue < 0)
        throw error("simulate_queued: need N >= 1, L >= 1, K >= 0, queue >= 0; got N = " + std::to_string(N) +
                    ", L = " + std::to_string(L) + ", K = " + std::to_string(K) + ", queue = " + std::to_string(queue));
    K = std::min(K, N);  // as in simulate(): more buffers than steps are never used
    const double nan = std::numeric_limits<double>::quiet_NaN();
    const double t_read = std::isnan(c.t_read) ? c.t_io : c.t_read;
    const double t_d = c.t_io - t_read;  // distribution, on the host
    const double t_g = c.t_or - c.t_io;  // the group's work once its part has arrived

    std::vector<double> asked(static_cast<std::size_t>(N), 0.0);     // host asks for step s
    std::vector<double> started(static_cast<std::size_t>(N), 0.0);   // group starts step s
    std::vector<double> finished(static_cast<std::size_t>(N), 0.0);  // step s appears
    double disk_free = 0, host_free = 0;

    metrics::run_log log;
    log.frames_written = true;
    log.host_io_busy = N * c.t_io;
    log.frames.reserve(static_cast<std::size_t>(N));
    for (int s = 0; s < N; ++s) {
        const auto i = static_cast<std::size_t>(s);
        asked[i] = host_free;
        metrics::frame_record f{s, s % L, 0, 0, 0, nan, nan, nan, 0, 0};
        // The read may start once step s - K has been asked for (K = 0: when s itself is).
        const double may_read = s - K >= 0 ? asked[static_cast<std::size_t>(s - K)] : 0.0;
        f.read_start = std::max(disk_free, may_read);
        f.read_end = f.read_start + t_read;
        disk_free = f.read_end;
        double admitted = 0;  // the group's inbox has room for step s
        if (queue == 0) {
            if (s - L >= 0) admitted = finished[static_cast<std::size_t>(s - L)];
        } else if (s - queue * L >= 0) {
            admitted = started[static_cast<std::size_t>(s - queue * L)];
        }
        host_free = std::max(std::max(f.read_end, host_free) + t_d, admitted);  // the host's send is admitted
        const double previous = s - L >= 0 ? finished[static_cast<std::size_t>(s - L)] : 0.0;
        started[i] = std::max(host_free, previous);
        f.distributed = started[i];  // as the pipeline logs it: when the group's nodes took their parts
        finished[i] = started[i] + t_g;
        f.assembled = f.written = finished[i];
        log.frames.push_back(f);
    }
    return log;
}

}  // namespace tvvr::model
