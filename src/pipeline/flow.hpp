// The messages of the pipeline, and what one run shares read-only with all its coroutines.
//
// The flow of one frame (this is where it is declared, and why it cannot deadlock):
// (each frame carries the L it is rendered under; with regrouping, see the end of this comment)
//
//   host distributor --data--> node (its group's nodes; data inbox, bounded)
//   node frame task  --peer--> the other nodes of its group (peer inbox, drained by a router)
//   node frame task  --host--> host collector (host inbox, drained by the collector)
//
// The graph is acyclic: the distributor waits only on data inboxes; a node's main loop waits
// on its data inbox and on its window (released by its own frame tasks); a frame task waits on
// pieces from the same frame's tasks on the other nodes of its group, which exist because the
// host sends a frame to every node of a group before the next frame, and on the host inbox. The
// peer routers and the host collector never wait on anything but their own inbox (the
// collector also awaits frame writes, which depend on nothing). So every wait is on work that
// is already admitted further down the flow, and each frame completes.
//
// Regrouping (run_plan::may_regroup): the host picks each frame's L as it distributes it, and a
// node learns its group and rank for a frame from the frame's data message. The argument above
// still holds frame by frame: every node receives its frames in increasing order and the host
// sends each frame to all of its group before the next, so the earliest unfinished frame has all
// its nodes' earlier frames finished, a free permit on each, and its data in their inboxes; its
// peers' pieces exist. Peer messages are routed by frame (slots sized for the largest group), so
// frames of the old and the new partitioning never mix; the host's inbox counts a frame's pieces
// by that frame's group size.
//
// Words: a *frame* is a position in the run (0 .. frames - 1, the order the host distributes
// in); run_plan::points says which frame of the timeline it is and which steps it shows. A *step*
// is a time step of the series: the host reads each once (run_plan::read_steps) and keeps it
// while frames need it; each node keeps its part of it likewise (step_part, step_slice), so a step
// crosses to a node once however many of its frames show it. A step's part travels with the
// first frame that needs it (inside its frame_msg, or with slices just before it, to the same
// inbox), so "the host sends a frame to every node of a group before the next frame" above
// includes those parts, and a node takes them in its main loop while it holds the frame's permit:
// they wait on nothing.
#pragma once

#include <atomic>
#include <chrono>
#include <cstdint>
#include <limits>
#include <memory>
#include <string>
#include <variant>
#include <vector>

#include "composite/schedule.hpp"
#include "io/buffer.hpp"
#include "io/read_ahead.hpp"
#include "metrics/metrics.hpp"
#include "pipeline/plan.hpp"
#include "runtime/machine.hpp"
#include "runtime/mailbox.hpp"
#include "volume/series.hpp"

namespace tvvr::pipeline {

// Every message kind is its own struct, and each inbox takes a std::variant of its kinds.

// Host -> node (data inbox). A node keeps its part of each step its frames show (the voxels of
// its data box, node_state::steps) from the first of those frames to the last: a step's part is
// sent to a node once (once per L it renders the step's frames under), before the first frame
// that shows it, and a frame message names only the steps (view->point) and says from which step
// on the node must keep what it holds (keep_from): the host mirrors what each node holds by the
// same rule, so both agree on what is there without a reply.
//
// A step's voxels of the node's data box: with `bricks` cut from the host's read buffer; with
// `direct` the read buffer of the node's brick itself (pooled: the read-ahead's, which the node
// gives back with buffer_back once it holds the step no longer), or a copy of it when another
// group of the run shows the same step too (the read buffer goes to the last of them). It rides
// in the frame message of the first frame that shows the step on this node (one message a frame,
// as the data inbox holds one).
//
// With `bricks` the part is a view: `whole`, the step as the host read it, which every node of
// every group that shows the step reads its own data box out of in its init (`bytes` empty), so
// a step is copied once, by its read, and the nodes' inits run in parallel straight from it.
struct shared_step;
struct step_part {
    int step = -1;  // the series step
    box3 box;
    io::aligned_buffer bytes;  // huge pages for a brick: no page fault per 4 KiB (common/huge_pages.hpp)
    bool pooled = false;
    std::shared_ptr<shared_step> whole;  // bricks: the step this part is a view of
};
// A step the host read, shared read-only by the host and the nodes it sends views of it to. Its
// read buffer belongs to the read-ahead's pool: the holder that lets go last (release() returns
// true, once) moves `read` out and gives it back (a node sends it to the host as buffer_back),
// so the pool reuses it for a later step and no fresh memory is faulted per step. Nothing but
// release() is written after the host hands the first view out.
struct shared_step {
    io::aligned_buffer read;          // the read-ahead's buffer
    std::vector<std::byte> decoded;   // the voxels when the read buffer is not them (gunzip, byte swap)
    std::span<const std::byte> voxels() const {
        return decoded.empty() ? std::span<const std::byte>(read.span()) : std::span<const std::byte>(decoded);
    }
    // Holders: the host while it keeps the step, and each view it sent that a node still holds.
    // The host adds one before it sends a view (it holds one itself then, so the count never
    // passes through 0 early). acq_rel: every holder's reads of the voxels happen before the
    // last holder's move of the buffer (each release publishes, the last one acquires them all).
    std::atomic<int> holders{1};
    void hold() { holders.fetch_add(1, std::memory_order_relaxed); }
    bool release() { return holders.fetch_sub(1, std::memory_order_acq_rel) == 1; }
};
// `slices`: one z-slice of a step (box: that slice), every slice to every node of the group that
// needs the step, in z order, before the frame message; each node keeps the rows in its data box.
struct step_slice {
    int step = -1;
    int partitions = 1;  // the L of the frame it comes before (the receiver's data box follows)
    box3 box;
    io::aligned_buffer bytes;
};
// A frame: what it shows (view->point: one step, or two and the weight) and how it is rendered,
// with the parts of its steps this node does not hold yet, cut for this frame's L. The node
// renders it from the steps it holds, blending the two into its brick before the init (or, when
// it shows the same voxels as the node's previous frame under the same L, from the brick that
// frame's init made). After it, the node drops every step below keep_from (no later frame of the
// run shows them).
struct frame_msg {
    int frame = -1;      // position in the run (index into run_plan::points)
    int partitions = 1;  // the L this frame is rendered under
    std::shared_ptr<const frame_view> view;  // the frame's camera, map, range and weight (shared, read-only)
    int keep_from = 0;
    std::vector<step_part> parts;  // bricks, direct: new to this node (at most the frame's two)
    // And every step above keep_to: a timeline's frames show increasing steps, so it stays at
    // its end; tvvr explore's views jump between steps, and its nodes keep the one they show.
    int keep_to = std::numeric_limits<int>::max();
};
// --on-error skip: a step of the frame could not be read; the frame is not rendered. keep_from
// as for frame_msg.
struct frame_skipped {
    int frame = -1;
    int partitions = 1;
    int keep_from = 0;
    int keep_to = std::numeric_limits<int>::max();
};
// After the last frame, to every node: no frame follows (a node does not know in advance which
// frames are its own when the run may regroup).
struct frames_over {
    int frame = -1;  // none
    int partitions = 0;
};
using data_msg = std::variant<step_slice, frame_msg, frame_skipped, frames_over>;

// Node -> node within a group (peer inbox).
// A layer of the partial image: what rank `from` sends in compositing round `round`.
struct peer_piece {
    int frame = -1;
    int round = 0;
    int from = -1;  // the sender's rank in the group
    std::vector<float> pixels;
};
// Lockstep: rank `from` reached the end of stage `stage` (0 init, 1 ray casting, 2 compositing).
struct peer_barrier {
    int frame = -1;
    int stage = 0;
    int from = -1;
};
// A node's note to its own router that its frames are over (sent last, to itself).
struct peers_done {};
using peer_msg = std::variant<peer_piece, peer_barrier, peers_done>;

// Node -> host (host inbox), and the host's notes to its own collector.
// A finished span of a frame from node `from`, with the moments its stages ended there.
struct frame_span {
    int frame = -1;
    int from = -1;  // node id
    composite::pixel_span span;
    std::vector<float> pixels;
    double init_end = 0, raycast_end = 0, composite_end = 0, distributed = 0;
    // When the node finished decoding its compressed brick of the frame's steps (direct from a
    // compressed store); NaN when it decoded nothing for this frame.
    double decode_end = std::numeric_limits<double>::quiet_NaN();
};
// direct, and bricks' shared steps: a read buffer the node is done with, back to the read-ahead's pool.
struct buffer_back {
    io::aligned_buffer buffer;
};
// A node's totals, sent once, after its last frame.
struct node_done {
    int from = -1;
    metrics::node_record totals;
    std::uint64_t composite_bytes = 0;  // bytes this node sent to its peers
};
// The host's note to its collector: a frame was skipped (--on-error skip), and why.
struct skip_note {
    int frame = -1;
    int step = -1;  // the step that could not be read
    std::string why;
};
using host_msg = std::variant<frame_span, buffer_back, node_done, skip_note>;

// What a run's coroutines read besides the plan: the test hooks, the progress callback, and
// the clock of every metric. Built by run_animation() before the machine starts, never
// written after; every member is borrowed from run_animation()'s frame.
struct run_context {
    const run_plan& plan;
    const run_hooks& hooks;
    const progress_fn& on_frame;
    const regroup_fn& regroup;  // empty: every frame at plan.flow.part
    const appear_fn& on_appear;
    std::chrono::steady_clock::time_point t0;

    double since_start(std::chrono::steady_clock::time_point t) const {
        return std::chrono::duration<double>(t - t0).count();
    }
    double now() const { return since_start(std::chrono::steady_clock::now()); }
};

// The mailboxes of a run, owned by animate() and outliving the machine's run.
struct mailboxes {
    std::vector<std::unique_ptr<runtime::mailbox<data_msg>>> data;  // per node
    std::vector<std::unique_ptr<runtime::mailbox<peer_msg>>> peer;  // per node
    std::unique_ptr<runtime::mailbox<host_msg>> host;
    void close_all();
    // Every node's data and peer inbox and the host's, of the plan's capacities (a frame's
    // pieces from every peer fit, so a fast peer never waits on a slow receiver's router).
    static mailboxes for_plan(const run_plan& plan);
};

// What the host measures; written on the host thread only, read after the run.
struct host_totals {
    std::vector<metrics::frame_record> frames;
    std::vector<metrics::node_record> nodes;
    int max_in_flight = 0;
    std::vector<std::pair<int, std::string>> skipped;  // series step, the error (once per step)
    std::uint64_t composite_bytes = 0;
};

// The host's reads, one step_spec per step of plan.read_steps, in order. Any thread, before the run.
std::vector<io::step_spec> read_plan(const run_plan& plan);

// The host's main coroutine: reads every frame through `ra`, distributes it to its group, and
// (in a collector it starts and joins) assembles, writes and measures the frames.
// Runs on the host's thread only (runtime::host_id of `m`), once per run; `ra` and the I/O
// manager under it belong to the host's loop. `m`, `run`, `boxes` and `ra` are borrowed: they
// must outlive the coroutine (run_animation() owns them); `run` is only read. `out` is written on
// the host's thread only, and holds every finished frame, the nodes' totals and the skipped
// frames once m.run() has returned, also when the run failed. On return no read is in flight
// and the frame writer has finished.
class frame_output;
// `frames` (borrowed) is used on the frame writer's thread only.
asio::awaitable<void> host_main(runtime::machine& m, const run_context& run, mailboxes& boxes, io::read_ahead& ra,
                                host_totals& out, frame_output& frames);

// Node `node`'s main coroutine: receives its part of each of its group's frames from its data
// inbox, in frame order, and runs one frame task per frame (at most plan.flow.window at once).
// Runs on node `node`'s thread only, once per run. `m`, `run` and `boxes` are borrowed and
// must outlive it; the node touches only its own inboxes (boxes.data[node], boxes.peer[node])
// and sends to its group's peer inboxes and the host's inbox. Every payload it receives is
// its own; what it sends (pixels, read buffers given back) belongs to the receiver. Returns
// after every task it started has ended and, unless the run stopped, after sending the host
// its node_done totals.
asio::awaitable<void> node_main(runtime::machine& m, const run_context& run, mailboxes& boxes, int node);

}  // namespace tvvr::pipeline
