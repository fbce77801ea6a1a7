// The pipelined animator: P nodes in L groups render the steps of a series while the host reads
// ahead, distributes, collects and writes; every moment of every step is measured.
#pragma once

#include <chrono>
#include <cstdint>
#include <string>

#include "io/backend.hpp"
#include "metrics/metrics.hpp"
#include "pipeline/auto_run.hpp"
#include "pipeline/options.hpp"
#include "pipeline/plan.hpp"
#include "volume/series.hpp"

namespace tvvr::pipeline {

struct result {
    metrics::run_log log;         // one frame_record per frame that appeared, one node_record per node
    resolved_range range;         // the value range the transfer function used, and its source
    io::backend_kind backend = io::backend_kind::automatic;  // the I/O backend that ran
    std::string placement_note;   // non-empty when nodes shared cores
    bool pinned = false;          // nodes ran on distinct cores
    int max_frames_in_flight = 0;       // most frames between read start and appearance at once
    int frames_in_flight_bound = 0;     // what K, L and the node window allow (run_plan)
    std::uint64_t composite_bytes = 0;  // bytes that crossed between nodes in compositing
    // The run's reads, by its I/O manager's counters (the range scan's reads that the run took
    // over are not counted again): bytes read, and steps in memory (read or taken over).
    std::uint64_t bytes_read = 0;
    int steps_read = 0;
    int signal = 0;               // the signal that stopped the run (catch_signals), else 0
    int movie_frames = 0;         // frames in the movie (--movie)
    std::vector<std::pair<int, std::string>> skipped;  // --on-error skip: series step, why
    // -L auto (plan.flow.auto_partitions()): what its regroup policy did; none otherwise.
    std::optional<regroup_report> regroup;
    std::chrono::steady_clock::time_point t0;  // the moment the log's times count from
    // Set when the run failed (runtime::run_error, naming the node): `log` then holds exactly the
    // frames that appeared before it stopped.
    std::exception_ptr error;
};

// Runs `plan` (make_plan): P node threads and the host render every frame, and this returns
// when every frame has appeared or the run stopped; the frames are in plan.output.out_dir unless
// plan.output.write_frames is false. A failure during the run (runtime::run_error, naming the
// node) is returned in result::error with the log of what appeared before it (the CLI writes its
// CSVs, then reports it); frames already written stay intact. Blocks the calling thread, which
// must not be a node of another run. `on_frame`, `hooks`, `regroup` and `on_appear` are called on
// the host's thread; `regroup` (plan.hpp) picks each frame's L when the plan allows more than one;
// `on_appear` gets each frame's row and assembled image once it has appeared (the live view).
// With -L auto (plan.flow.auto_partitions()) the run's regroup_policy (auto_run.hpp) picks each
// frame's L instead of `regroup`, reading and refreshing its cache, and its report is
// result::regroup. `on_partitions` hears the L the run renders at: on the calling thread before
// the first frame, then on the host's thread before the first frame of each new L (the CLI
// records it in the output directory's manifest).
result run_animation(const run_plan& plan, const progress_fn& on_frame = {}, const run_hooks& hooks = {},
                     const regroup_fn& regroup = {}, const appear_fn& on_appear = {},
                     const partitions_fn& on_partitions = {});

// The same, but a failure during the run is thrown as runtime::run_error.
result animate(const run_plan& plan, const progress_fn& on_frame = {}, const run_hooks& hooks = {},
               const regroup_fn& regroup = {});

// make_plan(s, o), then animate: the tests' and benchmarks' way in. Bad options throw
// tvvr::error before anything runs.
result animate(const series& s, const options& o, const progress_fn& on_frame = {}, const run_hooks& hooks = {});

}  // namespace tvvr::pipeline
