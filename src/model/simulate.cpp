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
    return simulate(c, std::vector<int>(static_cast<std::size_t>(std::max(N, 0)), 1), L, K);
}

metrics::run_log simulate_queued(const step_cost& c, int N, int L, int K, int queue) {
    return simulate_queued(c, std::vector<int>(static_cast<std::size_t>(std::max(N, 0)), 1), L, K, queue);
}

std::vector<int> timeline_reads(int steps, int frames, bool linear) {
    if (steps < 1 || frames < 0)
        throw error("model: a timeline needs at least one step and no negative number of frames; got " + std::to_string(steps) +
                    " steps, " + std::to_string(frames) + " frames");
    if (frames == 0) return std::vector<int>(static_cast<std::size_t>(steps), 1);
    std::vector<int> reads;
    int held = -1;  // the last step read
    for (int f = 0; f < frames; ++f) {
        const double t = frames == 1 ? 0.0 : f == frames - 1 ? steps - 1.0 : (steps - 1.0) * f / (frames - 1);
        int i = std::min(static_cast<int>(std::floor(t)), steps - 1);
        double w = t - i;
        if (w < 1e-9) w = 0;
        if (w > 1 - 1e-9) {
            ++i;
            w = 0;
        }
        const int last = w == 0 ? i : linear ? i + 1 : (w < 0.5 ? i : i + 1);
        reads.push_back(std::max(0, last - held));
        held = std::max(held, last);
    }
    return reads;
}

metrics::run_log simulate(const step_cost& c, const std::vector<int>& reads, int L, int K) {
    const int N = static_cast<int>(reads.size());
    if (N < 1 || L < 1 || K < 0)
        throw error("simulate: need N >= 1, L >= 1, K >= 0; got N = " + std::to_string(N) +
                    ", L = " + std::to_string(L) + ", K = " + std::to_string(K));
    int steps = 0;
    for (int r : reads) steps += r;
    // More buffers than steps are never used: step j takes buffer j mod K, free from the start.
    K = std::min(K, std::max(steps, 1));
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
    log.host_io_busy = steps * t_read + N * t_d;
    log.frames.reserve(static_cast<std::size_t>(N));
    int step = 0;  // the next step to read
    for (int s = 0; s < N; ++s) {
        const auto g = static_cast<std::size_t>(s % L);
        const int r = reads[static_cast<std::size_t>(s)];
        metrics::frame_record f{s, s % L, 0, 0, 0, nan, nan, nan, 0, 0};
        f.frame = s;
        if (K == 0) {
            // The paper: one operation from disk to the group's nodes.
            f.read_start = std::max({disk_free, distributor_free, group_free[g]});
            f.read_end = f.read_start + r * t_read;
            f.distributed = f.read_end + t_d;
            f.assembled = f.read_end + t_g;
        } else {
            // Each new step takes its buffer once the frame that last held it was distributed.
            f.read_start = disk_free;
            double at = disk_free;
            for (int k = 0; k < r; ++k) {
                const double start = std::max(at, buffer_free[static_cast<std::size_t>((step + k) % K)]);
                if (k == 0) f.read_start = start;
                at = start + t_read;
            }
            f.read_end = r > 0 ? at : disk_free;
            const double dist_start = std::max({f.read_end, distributor_free, group_free[g]});
            f.distributed = dist_start + t_d;
            f.assembled = dist_start + t_g;
            // The frame's steps stay held until it is distributed: their buffers come free then
            // (a frame that reads nothing holds the last step read).
            for (int j = r > 0 ? step : std::max(0, step - 1); j < step + std::max(r, 1) && j < step + K; ++j)
                buffer_free[static_cast<std::size_t>(j % K)] = std::max(buffer_free[static_cast<std::size_t>(j % K)], f.distributed);
        }
        f.written = f.assembled;
        if (r > 0) disk_free = f.read_end;
        step += r;
        distributor_free = f.distributed;
        group_free[g] = f.assembled;
        log.frames.push_back(f);
    }
    return log;
}

metrics::run_log simulate_queued(const step_cost& c, const std::vector<int>& reads, int L, int K, int queue) {
    const int N = static_cast<int>(reads.size());
    if (N < 1 || L < 1 || K < 0 || queue < 0)
        throw error("simulate_queued: need N >= 1, L >= 1, K >= 0, queue >= 0; got N = " + std::to_string(N) +
                    ", L = " + std::to_string(L) + ", K = " + std::to_string(K) + ", queue = " + std::to_string(queue));
    int steps = 0;
    for (int r : reads) steps += r;
    K = std::min(K, std::max(steps, 1));  // as in simulate(): more buffers than steps are never used
    const double nan = std::numeric_limits<double>::quiet_NaN();
    const double t_read = std::isnan(c.t_read) ? c.t_io : c.t_read;
    const double t_d = c.t_io - t_read;  // distribution, on the host
    const double t_g = c.t_or - c.t_io;  // the group's work once its part has arrived

    std::vector<double> asked(static_cast<std::size_t>(std::max(steps, 1)), 0.0);  // host asks for step j
    std::vector<double> started(static_cast<std::size_t>(N), 0.0);                // group starts frame s
    std::vector<double> finished(static_cast<std::size_t>(N), 0.0);               // frame s appears
    double disk_free = 0, host_free = 0;

    metrics::run_log log;
    log.frames_written = true;
    log.host_io_busy = steps * t_read + N * t_d;
    log.frames.reserve(static_cast<std::size_t>(N));
    int step = 0;  // the next step to read
    for (int s = 0; s < N; ++s) {
        const auto i = static_cast<std::size_t>(s);
        const int r = reads[i];
        metrics::frame_record f{s, s % L, 0, 0, 0, nan, nan, nan, 0, 0};
        f.frame = s;
        // The host asks for the frame's new steps when it turns to the frame; step j may be read
        // once step j - K has been asked for (K = 0: when j itself is).
        for (int k = 0; k < r; ++k) asked[static_cast<std::size_t>(step + k)] = host_free;
        f.read_start = f.read_end = host_free;  // a frame whose steps are held reads nothing
        double at = disk_free;
        for (int k = 0; k < r; ++k) {
            const int j = step + k;
            const double may_read = j - K >= 0 ? asked[static_cast<std::size_t>(j - K)] : 0.0;
            const double start = std::max(at, may_read);
            if (k == 0) f.read_start = start;
            at = start + t_read;
        }
        if (r > 0) f.read_end = disk_free = at;
        step += r;
        double admitted = 0;  // the group's inbox has room for frame s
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
