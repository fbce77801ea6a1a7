// What a caller asks of one run of the pipelined animator: its flow, I/O, view and output parts.
#pragma once

#include <cstdint>
#include <filesystem>
#include <optional>
#include <vector>

#include "common/names.hpp"
#include "composite/schedule.hpp"
#include "io/settings.hpp"
#include "model/choose.hpp"
#include "output/settings.hpp"
#include "pipeline/range.hpp"
#include "pipeline/timeline.hpp"
#include "render/view_settings.hpp"
#include "runtime/pinning.hpp"

namespace tvvr::pipeline {

// How a step's voxels reach the nodes of its group (the paper measured the first and proposed
// the other two).
enum class distribution {
    slices,  // the host sends every z-slice to every node of the group; each keeps its part
    bricks,  // the host cuts the group's bricks (ghost layer included); each node gets its own
    direct,  // a bricked store (tvvr convert): each brick is read into a buffer that goes to its node
};
enum class sync_mode {
    dataflow,  // a node runs on as soon as its inputs are there, two steps at a time
    lockstep,  // a group-wide barrier after init, ray casting and compositing, one step at a time
};

inline constexpr enum_name<distribution> distribution_names[] = {
    {distribution::slices, "slices"}, {distribution::bricks, "bricks"}, {distribution::direct, "direct"}};
inline constexpr enum_name<sync_mode> sync_mode_names[] = {{sync_mode::dataflow, "dataflow"},
                                                           {sync_mode::lockstep, "lockstep"}};
inline const char* distribution_name(distribution d) { return name_in(distribution_names, d).data(); }
inline const char* sync_name(sync_mode s) { return name_in(sync_mode_names, s).data(); }

// The frame files' formats are the output module's; the pipeline names them as it always did.
using output::frame_format;
using output::frame_format_names;

// -L auto: how the regroup policy (regroup.hpp) chooses each frame's L during the run.
struct regroup_settings {
    model::criterion criterion = model::criterion::overall;  // --criterion
    int calibration_steps = 4;     // per group, at most; fewer on short runs (a third of the run at most)
    std::filesystem::path cache;   // the cache directory (model::cache_dir()); empty: no cache
    bool recalibrate = false;      // --recalibrate: ignore the cached calibration (and store a new one)
    std::int64_t cache_max_age_s = 7 * 86400;
    double hysteresis = 0.10;      // a new L must be predicted this much faster (after its switching cost)
    int confirmations = 2;         // ... at this many checks in a row (a smoke run flapped on one 6% check)
};

// The flow part of a run: how the nodes are grouped and how frames flow between them and the
// host, as asked; the run plan holds it checked with the sizes it implies (run_plan::flow).
struct flow_settings {
    int processors = 1;  // P
    // L; must divide P (the L of the first frame when the run may regroup). 0: -L auto, every
    // divisor of P allowed and each frame's L chosen by the regroup policy (`regroup`).
    int partitions = 1;
    // Other L the run may move to between frames without stopping; each must divide P. Which L
    // each frame gets is then decided during the run (regroup_fn).
    std::vector<int> regroup_to;
    regroup_settings regroup;  // with partitions 0
    distribution dist = distribution::bricks;
    sync_mode sync = sync_mode::dataflow;
    runtime::pin_mode pin = runtime::pin_mode::automatic;
    composite::strategy compositor = composite::strategy::automatic;
    bool auto_partitions() const { return partitions == 0; }
};

// What a caller asks of one run, with the library's defaults (the CLI starts from these too):
// one part per module that owns it, each that module's settings type. Unchecked: make_plan
// (plan.hpp) checks each part (and them against the series) and holds them in the run plan.
struct options {
    flow_settings flow;
    io::settings io;
    render::view_settings view;
    output::settings output;

    // The timeline (timeline.hpp): --steps selects the steps before it is built (none: all);
    // --frames spreads that many frames over the selection's time (0: one frame per step);
    // --time-interpolation says what a frame between two steps shows.
    std::optional<step_selection> steps;
    int frames = 0;
    time_interpolation interpolation = time_interpolation::linear;
    // The timeline's frames to render, by number, increasing (empty: all). --resume passes the
    // missing ones.
    std::vector<int> only_frames;
    // The range an earlier plan of the same run resolved: taken as it is, so the series is not
    // scanned again.
    std::optional<resolved_range> known_range;
    // SIGINT and SIGTERM stop the run: no new step is read, frames in flight are dropped, the
    // frames that appeared are kept and reported. A second signal ends the process at once.
    bool catch_signals = false;
};

}  // namespace tvvr::pipeline
