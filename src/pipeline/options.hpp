// What shapes one run of the pipelined animator: partitioning, I/O, distribution, sync, view.
#pragma once

#include <array>
#include <cstdint>
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include "common/camera_params.hpp"
#include "common/names.hpp"
#include "common/value_range.hpp"
#include "composite/schedule.hpp"
#include "io/io_manager.hpp"
#include "output/annotate.hpp"
#include "output/movie.hpp"
#include "pipeline/range.hpp"
#include "pipeline/timeline.hpp"
#include "render/raycast.hpp"
#include "render/transfer_function.hpp"
#include "runtime/pinning.hpp"
#include "volume/scalar.hpp"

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
enum class frame_format { exr, png, both, none };  // none: only the movie

inline constexpr enum_name<distribution> distribution_names[] = {
    {distribution::slices, "slices"}, {distribution::bricks, "bricks"}, {distribution::direct, "direct"}};
inline constexpr enum_name<sync_mode> sync_mode_names[] = {{sync_mode::dataflow, "dataflow"},
                                                           {sync_mode::lockstep, "lockstep"}};
inline constexpr enum_name<frame_format> frame_format_names[] = {
    {frame_format::exr, "exr"}, {frame_format::png, "png"}, {frame_format::both, "both"}, {frame_format::none, "none"}};
inline const char* distribution_name(distribution d) { return name_in(distribution_names, d).data(); }
inline const char* sync_name(sync_mode s) { return name_in(sync_mode_names, s).data(); }

// What a caller asks of one run, with the library's defaults (the CLI starts from these too).
// Unchecked: make_plan (plan.hpp) checks it against the series and derives the run plan.
struct options {
    int processors = 1;  // P
    int partitions = 1;  // L; must divide P (the L of the first frame when the run may regroup)
    // Other L the run may move to between frames without stopping (-L auto: every divisor of P);
    // each must divide P. Which L each frame gets is then decided during the run (regroup_fn).
    std::vector<int> regroup_to;
    int readahead = 1;   // K: steps the host reads ahead of the one it distributes
    io::io_options io;
    distribution dist = distribution::bricks;
    sync_mode sync = sync_mode::dataflow;
    runtime::pin_mode pin = runtime::pin_mode::automatic;

    tvvr::camera_params camera;
    std::filesystem::path camera_path;  // --camera-path: JSON keyframes (render/camera_path.hpp)
    render::tf_request transfer_function;  // --tf, --tf-name, --tf-range, --opacity-scale
    render::render_options render;
    composite::strategy compositor = composite::strategy::automatic;
    std::optional<value_range> range;  // --range; else the headers', else a scan
    range_mode range_scope = range_mode::series;  // --range per-step: each frame by its own step's min/max
    // The range an earlier plan of the same run resolved (-L auto's stretches, the report's plan):
    // taken as it is, so the series is not scanned again.
    std::optional<resolved_range> known_range;
    // The per-step min/max cache a scan looks in and writes to (range_cache.hpp); empty: none.
    // The CLI passes $XDG_CACHE_HOME/tvvr (else ~/.cache/tvvr).
    std::filesystem::path range_cache_dir;

    // --memory-budget: the resident memory the run may use, in bytes; nullopt: the default,
    // default_memory_budget() (plan.hpp). Read-ahead shrinks first to fit it.
    std::optional<std::uint64_t> memory_budget;
    // Memory the caller holds beside the run, counted against the budget: the live view's
    // frame cache and send buffers (app/live_view).
    std::uint64_t caller_bytes = 0;

    bool write_frames = true;  // false: --no-output (frames appear when assembled)
    std::filesystem::path out_dir;
    frame_format format = frame_format::exr;
    std::array<float, 3> background{0.0f, 0.0f, 0.0f};
    output::annotation_set annotations;  // drawn on PNG and movie frames, recorded in EXR headers
    std::string variable;                // the legend's caption; empty: the series' variable (--var or the reader's choice)
    std::filesystem::path movie;         // --movie: .mp4 or .webm, empty for none
    output::movie_settings movie_settings;
    // --resume with --movie: the movie is made from the PNG frame files of the whole timeline once
    // the run has rendered the missing ones (it needs PNG frames), not fed frame by frame.
    bool movie_from_files = false;

    // --on-error skip: a step that cannot be read or decoded (vanished, truncated, corrupt) is
    // skipped and reported in the result; otherwise it stops the run.
    bool skip_unreadable_steps = false;

    // The timeline (timeline.hpp): --steps selects the steps before it is built (none: all);
    // --frames spreads that many frames over the selection's time (0: one frame per step);
    // --time-interpolation says what a frame between two steps shows.
    std::optional<step_selection> steps;
    int frames = 0;
    time_interpolation interpolation = time_interpolation::linear;
    // The timeline's frames to render, by number, increasing (empty: all). --resume passes the
    // missing ones.
    std::vector<int> only_frames;
    // SIGINT and SIGTERM stop the run: no new step is read, frames in flight are dropped, the
    // frames that appeared are kept and reported. A second signal ends the process at once.
    bool catch_signals = false;
};

}  // namespace tvvr::pipeline
