// Per-group-size step costs t_io(p), t_or(p) (and t_read(p)): measured, read or written as CSV.
#pragma once

#include <filesystem>
#include <map>
#include <string>
#include <utility>
#include <vector>

#include "metrics/metrics.hpp"
#include "model/equations.hpp"

namespace tvvr::model {

// t_io(p), t_or(p), t_read(p) by group size p. t_read is NaN when unknown (the paper's
// costs, or a person's file without that column); only read-ahead predictions need it.
class calibration {
public:
    // Throws tvvr::error unless p >= 1 and 0 <= t_io <= t_or (t_read, when known, <= t_io).
    void set(int group_size, const step_cost& c);

    bool has(int group_size) const { return costs_.count(group_size) != 0; }
    bool has_read_split() const;  // every entry knows t_read

    // Throws tvvr::error "no calibration for group size p (calibrated: 1, 2, 4)".
    const step_cost& at(int group_size) const;

    const std::map<int, step_cost>& entries() const { return costs_; }

private:
    std::map<int, step_cost> costs_;
};

// From measured runs, one or more per group size (the paper used one-partition runs: L = 1,
// group size = P; runs with L > 1 and K = 0 serve as well). Per step of a run:
//   t_io = distributed - read_start, t_or = appears - read_start, t_read = read_end - read_start;
// each cost is the median over all steps of all runs of that group size (robust to a cold
// first step). Throws tvvr::error for an empty list or a run without frames.
calibration calibrate(const std::vector<std::pair<int, metrics::run_log>>& runs);

// From multi-step K = 0 runs of tvvr's pipeline (one or more per group size, any L: each group's
// steps are read separately), where a step may wait in the group's inbox while the previous one
// renders, so t_io and t_or cannot be read off one step as calibrate() does. A run with L groups
// of p measures t_g(p) while the other groups render too: the contention for cores, memory and
// the host that the predicted run will have. `distributed` is when the group took the step (its
// last node received its part), as the pipeline logs it. A step *ends* at composite_end (its
// appearance when that is NaN, as in the simulator's logs): the host may show frames later, and
// several at once when its thread was busy. Steps are taken in order of end; the first is left
// out when there are others (cold: fresh bricks, page faults: 10x a warm init for 128^3 here).
// For each other step, with `free` the end of its group's step before (busy until then):
//   t_read = median of read_end - read_start (the read starts when the host asks: no queue);
//   t_d    = median of distributed - max(read_end, free), at least 0: from when the group could
//            take the step to when it had it. In a CPU-bound run the host cut and sent the next
//            step while the group rendered, so t_d is hidden and comes out near 0;
//   t_g    = mean of end - max(distributed, free): the group's own work per step (the gap
//            between ends when CPU-bound, the step's own time when the group starved); the
//            mean because interleaved steps make the gaps alternate short and long;
//   t_io = t_read + t_d, t_or = t_io + t_g.
// Throws tvvr::error for an empty list or a run without frames.
calibration calibrate_pipelined(const std::vector<std::pair<int, metrics::run_log>>& runs);

// The calibration as it holds when P nodes share `cores` cores and all L = P / p groups are
// busy: each group's work after its volume arrived, t_or - t_io, takes max(1, P / cores) /
// max(1, p / cores) times as long as in its one-partition run, which had the machine to itself
// (p nodes on min(p, cores) cores). t_io and t_read stay (the host has its own thread, mostly
// waiting on I/O). The identity when P <= cores. Throws tvvr::error for P or cores < 1.
calibration on_shared_cores(const calibration& cal, int P, int cores);

// CSV with the header group_size,t_io,t_or[,t_read] (seconds), one row per group size.
// t_read is written only when every entry knows it.
void write_calibration_csv(const std::filesystem::path& file, const calibration& c);
std::string calibration_csv(const calibration& c);  // the text write_calibration_csv writes
calibration read_calibration_csv(const std::filesystem::path& file);

}  // namespace tvvr::model
