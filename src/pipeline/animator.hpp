// The pipelined animator: P nodes in L groups render the steps of a series while the host reads
// ahead, distributes, collects and writes; every moment of every step is measured.
#pragma once

#include <cstdint>
#include <string>

#include "io/backend.hpp"
#include "metrics/metrics.hpp"
#include "pipeline/options.hpp"
#include "volume/series.hpp"

namespace tvvr::pipeline {

struct result {
    metrics::run_log log;         // one frame_record per rendered step, one node_record per node
    resolved_range range;         // the value range the transfer function used, and its source
    io::backend_kind backend = io::backend_kind::automatic;  // the I/O backend that ran
    std::string placement_note;   // non-empty when nodes shared cores
    bool pinned = false;          // nodes ran on distinct cores
    int max_frames_in_flight = 0;       // most frames between read start and appearance at once
    int frames_in_flight_bound = 0;     // what K, L and the node window allow (docs/pipeline.md)
    std::uint64_t composite_bytes = 0;  // bytes that crossed between nodes in compositing
    int signal = 0;               // the signal that stopped the run (catch_signals), else 0
    std::vector<std::pair<int, std::string>> skipped;  // --on-error skip: series step, why
    // Set when the run failed (runtime::run_error, naming the node): `log` then holds exactly the
    // frames that appeared before it stopped.
    std::exception_ptr error;
};

// Renders `s` with `o`. Blocks the calling thread until every frame has appeared (or the run
// stopped); the frames are in o.out_dir unless o.write_frames is false. Throws tvvr::error for
// bad options (an L that does not divide P, a direct distribution without a matching bricked
// store) and runtime::run_error, naming the node, when anything fails during the run; frames
// already written stay intact.
result animate(const series& s, const options& o);

// The same, but a failure during the run is returned in result::error with the log of what
// appeared before it, instead of being thrown (the CLI writes its CSVs, then reports it). Bad
// options still throw before anything runs.
result run_animation(const series& s, const options& o);

}  // namespace tvvr::pipeline
