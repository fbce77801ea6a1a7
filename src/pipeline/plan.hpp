// The checked run plan: everything one run decides, validated and derived once, before the first read.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <functional>
#include <map>
#include <memory>
#include <string>
#include <vector>

#include "common/camera_params.hpp"
#include "common/image.hpp"
#include "composite/schedule.hpp"
#include "io/io_manager.hpp"
#include "metrics/metrics.hpp"
#include "output/settings.hpp"
#include "pipeline/options.hpp"
#include "pipeline/range.hpp"
#include "pipeline/timeline.hpp"
#include "output/annotate.hpp"
#include "output/movie.hpp"
#include "render/camera.hpp"
#include "render/camera_path.hpp"
#include "render/preintegration.hpp"
#include "render/raycast.hpp"
#include "render/transfer_function.hpp"
#include "runtime/partition.hpp"
#include "runtime/pinning.hpp"
#include "volume/decompose.hpp"
#include "volume/series.hpp"

namespace tvvr::pipeline {

// Words: a *frame* is a point of the run's timeline (timeline.hpp): its number names its files;
// in the messages and the coroutines a frame is its position in the run (0 .. frames() - 1, the
// order in which the host distributes and the groups take them: frame f goes to group f mod L),
// points[f] says which timeline frame that is (all of them, or with --resume the missing ones).
// A *step* is a time step of the series: what the host reads, each once (read_steps), and what a
// frame shows, alone or blended with the next.
//
// make_plan() is the only place that checks what a caller asked for (with each part's own
// check, io::check, render::check and output::check, which it calls), and its errors are the
// only ones that speak of command-line options. Below it (runtime, io, model, the coroutines)
// values are valid by construction and only asserted.
// The flow part of a run, checked (flow_settings, as asked), and the sizes it implies
// (docs/pipeline.md).
struct flow_plan : flow_settings {
    runtime::partition part{1, 1};  // the partitioning of the first frame
    // Every L the run may render a frame under (part.groups() and regroup_to; with -L auto every
    // divisor of P, or the bricked store's), ascending.
    std::vector<int> allowed_L;
    int window = 2;                  // frames a node works on at once: 2 dataflow, 1 lockstep
    std::size_t data_capacity = 1;   // a node's data inbox, in messages: 1, or 16 slices
    std::size_t peer_capacity = 4;   // a node's peer inbox: a frame's pieces from every peer fit
    std::size_t host_capacity = 4;   // the host's inbox
    int frames_in_flight_bound = 0;  // K + 1 + L (window + 2), the largest L: frames between read and appearance
};

// The I/O part, checked (io::settings, as asked), the read-ahead's pool and the reads the range
// scan kept for the run.
struct io_plan : io::settings {
    int pool_steps = 3;  // read-ahead buffers, in steps: K + 2 (+ L with direct)
    // `readahead` is K as the run reads: --readahead, or less where the memory budget made it
    // shrink (make_plan); this is --readahead as asked.
    int readahead_asked = 1;
    // The range scan's read buffers of the first steps the run reads (as many as the pool holds
    // beside two: docs/formats.md) and its other buffers: the run's read-ahead takes them instead
    // of reading those steps again and faulting fresh pages. Null, or empty once a run took them.
    std::shared_ptr<kept_reads> kept;
};

// The view part, checked (render::view_settings, as asked), and what its files hold, loaded once.
struct view_plan : render::view_settings {
    // The camera path (--camera-path, or --orbit as a two-keyframe path); empty: a fixed camera.
    render::camera_path path;
    bool path_on_steps = false;  // the path was keyed by time and placed on the steps (render::place_on_steps)
    render::transfer_function tf;  // --tf; a camera path may change it frame by frame (run_plan::tf_of)
    // The camera path's keyframes that set a transfer function (position on the path, what the
    // keyframe named, the map loaded) or an opacity scale, in path order; both empty without.
    struct tf_key {
        double at = 0;
        std::string what;
        render::transfer_function tf;
    };
    std::vector<tf_key> tf_keys;
    std::vector<std::pair<double, double>> opacity_keys;  // (position, opacity scale)
};

struct run_plan {
    const series* input = nullptr;  // borrowed: the series must outlive the plan
    timeline line;                  // every frame of the run's timeline, and the selected steps
    std::vector<frame_point> points;  // points[frame]: the timeline frame the run renders at position frame
    std::vector<int> read_steps;    // the series steps the frames need, increasing: each is read once
    bool blends = false;            // some frame blends two steps (the host holds two at once)
    bool shared_steps = false;      // some step serves more than one frame (the nodes keep its parts)

    // The parts, each as its module's settings type, checked, with what it implies. Each is the
    // options' part as asked, taken whole (make_plan copies no field one by one).
    flow_plan flow;
    io_plan io;
    view_plan view;
    output::settings output;  // `variable` filled in (the series' when not asked); out_dir exists and is writable when frames are written
    bool catch_signals = false;

    // Resolved from the data.
    resolved_range range;  // the transfer function's value range (or each step's), and where it came from
    decomposition decomp;  // of the volume into one group's bricks (the store's with direct), at flow.part
    std::map<int, decomposition> decomps;  // by group size, for every L in flow.allowed_L
    // What the run needs at most (steps, bricks, images, nodes, movie, held, allocator), checked
    // against memory_budget: --memory-budget, or the default (default_memory_budget).
    std::uint64_t memory_bytes = 0;
    std::uint64_t memory_budget = 0;
    bool budget_given = false;  // --memory-budget was given

    int frames() const { return static_cast<int>(points.size()); }
    const frame_point& point(int frame) const { return points[static_cast<std::size_t>(frame)]; }
    // The value range a timeline frame is normalised by: the run's, or with --range per-step its
    // step's (for a blend, the two steps' ends blended with the frame's weight).
    value_range range_of(const frame_point& p) const;
    // Where on the camera path a timeline frame sits: its number for a path keyed by frame (and
    // --orbit), its position between the steps for one keyed by time (placed on the steps).
    double path_position(const frame_point& p) const;
    // The camera of a timeline frame; the orbit turns with the frame number, so a resumed run's
    // frames equal those of the whole run.
    render::camera camera_for(const frame_point& p) const;
    // The camera parameters a timeline frame is rendered and recorded with: the path's values at
    // its position, the focus filled in (the volume's centre unless set).
    camera_params params_for(const frame_point& p) const;
    // The transfer function a timeline frame is rendered with: plan.tf, or on a camera path that
    // changes it, the keyframes' maps blended (render::blend) and their opacity scale
    // interpolated linearly, both held beyond the first and last keyframe that sets them. A
    // pure function of the frame: every node of a group gets the same one. Any thread.
    render::transfer_function tf_of(const frame_point& p) const;
    // Messages a node of rank `rank` in a group of `group_size` receives per frame on its peer inbox.
    int peer_messages_per_frame(int group_size, int rank) const;
    // The decomposition of a group of `group_size` (one of allowed_L's group sizes).
    const decomposition& decomp_for(int group_size) const { return decomps.at(group_size); }
    bool may_regroup() const { return flow.allowed_L.size() > 1; }
};

// Everything a frame is rendered and written with besides its voxels: computed once, on the host,
// when it distributes the frame, and shared read-only by the frame's nodes and its writer (the
// OSPRay commit: no node builds a table, and nothing in render/ caches one).
struct frame_view {
    int frame = 0;       // position in the run
    frame_point point;   // the timeline frame: number, time, the steps it shows and their weight
    camera_params params;
    render::camera camera;
    render::transfer_function tf;
    value_range range;
    // The pre-integration table of `tf` (render_options::preint) with --sampling
    // preintegrated; null otherwise.
    std::shared_ptr<const render::preint_table> preint;
};

// The view of position `frame`. `previous` (the host's last view, or null) lends its table when
// the map is the same, so a run builds one per map, not one per frame. Host thread.
std::shared_ptr<const frame_view> make_view(const run_plan& plan, int frame, const frame_view* previous);

// The pre-integration table of `tf` with --sampling preintegrated (the previous view's when its
// map is the same: one table per map change, not per frame); null otherwise.
std::shared_ptr<const render::preint_table> preint_of(const run_plan& plan, const render::transfer_function& tf,
                                                     const frame_view* previous);

// The camera of timeline frame `p` with parameters `c`: the view is set up on the first step's
// world box and stays there; the frame's step is drawn where its own spacing and origin put it.
render::camera camera_of(const series& s, const camera_params& c, const frame_point& p);

// Limits on the work of one frame (make_plan refuses beyond them, naming the option): samples
// along one ray (the volume's diagonal in voxels over --step), and over the whole frame (times
// the pixels of --image). 10^12 samples is minutes per frame on a workstation.
inline constexpr double max_samples_per_ray = 1e6;
// What a node costs besides its bricks and images, in make_plan's memory check: its thread's
// touched stack, coroutine frames, mailboxes and event loop.
inline constexpr std::uint64_t node_overhead_bytes = 1u << 20;
inline constexpr double max_samples_per_frame = 1e12;
// The most steps a node holds its part of at once (flow.hpp: the parts stay while frames show
// them): the two of its latest frame, the two of the next one arriving, and two for each of the
// window's other frames that has not made its brick yet.
constexpr int node_parts_held(int window) { return 2 * (window + 1); }

// What the heap holds beyond the buffers alive, in make_plan's memory check: glibc keeps freed
// memory in its arenas (common/huge_pages.hpp's keep_freed_memory), one arena per thread that
// allocates, and frames and partial images freed on another thread than the one that made them
// fragment them. Measured: 64^3 floats at 256^2, P = 2, 100 steps: 31.8 MB resident where the
// buffers counted came to 23.5 MB beside what was resident at the plan.
inline constexpr std::uint64_t allocator_allowance_bytes = std::uint64_t{8} << 20;

// The memory budget without --memory-budget: half of the usable memory (usable_memory_bytes:
// physical memory, or the cgroup's or ulimit -v's limit when smaller), leaving the other half to
// the page cache the steps are read from and to the rest of the machine.
inline std::uint64_t default_memory_budget(std::uint64_t usable) { return usable / 2; }

// What a movie encoder holds for frames of width x height (make_plan's memory check): FFmpeg's
// and the codec's libraries, loaded when the movie starts, and their tables; then per pixel the
// frames in flight: libx264's preset "fast" looks 30 frames ahead and keeps each reference's
// half-pel planes with their borders, libvpx's VP9 up to 25 frames. Counted as 48 MiB and 256
// bytes a pixel, from the resident set with a movie less the same run without, P = 2, 28 steps
// of 64^3: H.264 31 MB at 64x64, 45 MB at 256x256, 75 MB at 640x480; VP9 58 MB at 256x256.
inline std::uint64_t movie_encoder_bytes(int width, int height) {
    return 256ull * static_cast<std::uint64_t>(width) * static_cast<std::uint64_t>(height) + (48ull << 20);
}

// Checks `o` against `s` and derives the plan. Throws tvvr::error, one line naming the option
// (or the file) and the problem: every check of check_options, then a step not in the series,
// --distribution direct without a store bricked for P/L, --compositor binary-swap for a group
// size that is not a power of two, a volume too small for the groups, too much work per frame, a
// run that needs more memory than the machine has, a bad camera against the volume, transfer
// function or camera path file, a movie, contact sheet, --metrics or --summary file that cannot
// be written, an output directory that cannot be made or written. Creates o.output.out_dir when
// frames are written, last, once every other check passed. Any thread; reads the series'
// headers only, and scans every step through an I/O manager of its own when no header gives the
// range (o.known_range aside), keeping the read buffers for the run when the series fits.
run_plan make_plan(const series& s, const options& o);

// Checks -P and -L alone (make_plan does too): throws tvvr::error naming them, listing the
// valid L for a bad L.
runtime::partition check_partition(int processors, int partitions);

// The most nodes a run may have on this machine: 16 a core, at least 64 (check_options).
int max_processors();

// The checks of make_plan that need no series: -P, -L (0 for -L auto), --regroup's, and each
// part's own (io::check, render::check, output::check, check_range for --range).
void check_options(const options& o);

// The --summary row's columns: these run options, then metrics::summary_derived_columns().
inline constexpr const char* summary_option_columns[] = {
    "P",      "L",      "K",          "image",         "distribution", "sync",    "compositor", "io",
    "bandwidth_mbps", "direct", "pinned", "partitions", "calibration_s", "dataset", "cores",
    // Memory: the budget the plan was checked against, and the process's peak resident set
    // (VmHWM, read when the report is written: the scan, the run and everything before it).
    "memory_budget_bytes", "peak_rss_bytes"};
std::vector<std::string> summary_columns();

// Test hooks: production code never fills them (the CLI passes none). Read by the run's
// coroutines on the threads named below.
struct run_hooks {
    // Host thread, with each assembled frame (series step, premultiplied RGBA) before it is
    // written: tests compare frames in float, before any file format rounds them.
    std::function<void(int, const tvvr::image&)> on_image;
    // The node of rank 0 of the frame's group throws when it starts this frame; -1 never.
    int inject_failure_at = -1;
    // The I/O manager's ring setup fails with this errno (0: it does not): the fallback path.
    int fake_ring_errno = 0;
    // This node's peer router throws std::bad_alloc when its first message arrives, as when the
    // message cannot be moved on for want of memory; -1 never.
    int router_fails_on = -1;
    // -L auto (regroup_policy): called every 2 L frames after the calibration with the frame about
    // to be distributed and the current L; a non-zero return is the L to move to, and the
    // policy's own checks stop.
    std::function<int(int, int)> force_partitions;
};

// Called on the host thread after each frame appears: frames done, frames in all.
using progress_fn = std::function<void(int, int)>;

// A run that may regroup (run_plan::may_regroup) asks this, on the host's thread, for the L of
// each frame before it distributes it: the frame, the L of the frame before (part.groups() for
// frame 0), and the records of the frames that have appeared so far (their `partitions` and
// `group` filled in). It returns one of plan.allowed_L. A change takes effect between two frames:
// the frames already sent finish under their own L while the next ones start under the new one
// (docs/pipeline.md, "Regrouping"); nothing stops, drains or is read again.
using regroup_fn = std::function<int(int frame, int L, const std::vector<metrics::frame_record>& appeared)>;

// Called with the L a run renders at, before its first frame and before the first of each new L.
using partitions_fn = std::function<void(int)>;

// Called on the host thread when a frame has appeared, with its metrics row and the assembled
// frame, which the host no longer needs and moves out (the live view hands both to its
// server's thread). It must not block: the host's loop waits for it.
using appear_fn = std::function<void(const metrics::frame_record&, tvvr::image&&)>;

}  // namespace tvvr::pipeline
