// The event log of one run (filled by the pipeline) and the figures derived from it.
#pragma once

#include <array>
#include <limits>
#include <cstdint>
#include <cstddef>
#include <string_view>
#include <vector>

namespace tvvr::metrics {

// The stages a rendering node is busy in, in the order one step passes through them.
// receive: taking its part of the volume (slices or brick) off its mailbox, or the direct read;
// init: gradients over its brick and ghost layer; raycast: the brick ray caster;
// composite: binary swap / direct send with the rest of its group;
// deliver: sending its piece of the final frame to the host;
// decode: decoding its brick of a compressed store (direct), between receive and init. It is
// last in the enum so that the indexes (and the columns made from them) of the others stay.
enum class stage { receive, init, raycast, composite, deliver, decode, count_ };
inline constexpr std::size_t stage_count = static_cast<std::size_t>(stage::count_);
std::string_view stage_name(stage s);

// One time step. Every time is in seconds since the run started, on one steady clock.
// A moment the run did not reach (or that does not exist, e.g. written with --no-output)
// is NaN.
struct frame_record {
    int step = 0;             // the series step it shows (the nearer of the two it blends), 0-based
    int group = 0;            // the group that rendered it: frame mod L (the frame is its place in the run)
    double read_start = 0;    // the host asked the I/O manager for the step
    double read_end = 0;      // the whole step is in memory (host buffer, or node buffers with direct)
    double distributed = 0;   // the last node of the group holds its part (encoded, from a compressed store)
    double init_end = 0;      // the last node of the group finished init
    double raycast_end = 0;   // the last node finished ray casting
    double composite_end = 0; // the last node finished compositing
    double assembled = 0;     // the host holds the whole frame
    double written = 0;       // the frame file is in place (renamed); NaN with --no-output
    int partitions = 0;       // L, the partitioning the run had when it rendered this step (0: unknown)
    double time = std::numeric_limits<double>::quiet_NaN();  // the step's physical time (series::time_of); NaN when the files give none
    double clipped = std::numeric_limits<double>::quiet_NaN();  // voxels outside the run's value range; NaN where the host does not see the voxels (direct)
    // The value range the frame was normalised by, and whether it is its own step's (--range
    // per-step) rather than the run's; NaN when unknown (a file from before these columns).
    double range_lo = std::numeric_limits<double>::quiet_NaN(), range_hi = std::numeric_limits<double>::quiet_NaN();
    bool range_per_step = false;
    int frame = 0;     // its number on the run's timeline (its file name's); the step when frames are steps
    float weight = 0;  // a blend's weight of its later step (0: one step; pipeline/timeline.hpp)
    // The last node of the group finished decoding its brick (direct from a compressed store;
    // between distributed and init_end). NaN when no node decoded anything for this frame.
    double decode_end = std::numeric_limits<double>::quiet_NaN();
};

// One rendering node: seconds it spent busy in each stage over the whole run.
struct node_record {
    int node = 0;   // 0 .. P-1
    int group = 0;  // node / (P/L)
    std::array<double, stage_count> busy{};  // indexed by stage
    std::uint64_t nonfinite_voxels = 0;      // masked voxels its bricks held: NaN, infinite, or <= 0 on the log scale (drawn in the NaN colour)

    double& operator[](stage s) { return busy[static_cast<std::size_t>(s)]; }
    double operator[](stage s) const { return busy[static_cast<std::size_t>(s)]; }
};

// Everything one run measured. The pipeline appends one frame_record per step (any order)
// and one node_record per rendering node (all P of them, idle ones included, since
// utilisation divides by their number).
// The camera one frame was rendered with (its camera path's values at its step).
struct frame_camera {
    int frame = 0;  // frame_record::frame
    double azimuth_deg = 0, elevation_deg = 0, distance = 0, fov_deg = 0, roll_deg = 0, zoom = 1;
    std::array<double, 3> focus{0, 0, 0};  // world units
};

struct run_log {
    std::vector<frame_record> frames;
    std::vector<frame_camera> cameras;  // by frame; the frames CSV joins them to `frames`
    std::vector<node_record> nodes;
    double host_io_busy = 0;      // seconds the host's I/O (reads, plus distribution) was busy
    bool frames_written = true;   // false with --no-output: frames appear when assembled
};

// When frame f appears to the user: written, or assembled when nothing is written.
double appears(const frame_record& f, const run_log& log);

// The figures of DESIGN.md "Metrics"; docs/metrics.md defines each.
struct derived {
    double startup_latency_s = 0;  // first appearance
    double overall_s = 0;          // last appearance
    double interframe_s = 0;       // (overall - startup) / (N - 1); 0 when N = 1
    double gap_max_s = 0;          // largest gap between consecutive appearances; 0 when N = 1
    double gap_spread_s = 0;       // population standard deviation of those gaps; 0 when N = 1
    double t_io_mean_s = 0;        // mean of read_end - read_start: the read's own duration
    double t_wait_mean_s = 0;      // mean of distributed - read_end: distribution and queueing (host buffer, inbox)
    double t_or_mean_s = 0;        // mean of appears - read_start
    double node_utilisation = 0;   // sum of all busy / (nodes x overall); busy never counts a wait, so <= 1
    double io_utilisation = 0;     // host_io_busy / overall
    int frames = 0;                // N
};

// Throws tvvr::error when the log has no frames or a frame never appeared (NaN).
derived derive(const run_log& log);

}  // namespace tvvr::metrics
