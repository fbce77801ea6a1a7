// The messages of the pipeline and the state one run shares read-only with all its coroutines.
//
// The flow of one frame (this is where it is declared, and why it cannot deadlock):
//
//   host distributor --data--> node (its group's nodes; data inbox, bounded)
//   node step task   --peer--> the other nodes of its group (peer inbox, drained by a router)
//   node step task   --host--> host collector (host inbox, drained by the collector)
//
// The graph is acyclic: the distributor waits only on data inboxes; a node's main loop waits
// on its data inbox and on its window (released by its own step tasks); a step task waits on
// pieces from the same step's tasks on the other nodes of its group, which exist because the
// host sends a step to every node of a group before the next step, and on the host inbox. The
// peer routers and the host collector never wait on anything but their own inbox (the
// collector also awaits frame writes, which depend on nothing). So every wait is on work that
// is already admitted further down the flow, and each step completes.
#pragma once

#include <chrono>
#include <cstdint>
#include <string>
#include <memory>
#include <vector>

#include "composite/schedule.hpp"
#include "io/buffer.hpp"
#include "io/read_ahead.hpp"
#include "metrics/metrics.hpp"
#include "pipeline/options.hpp"
#include "render/camera.hpp"
#include "render/transfer_function.hpp"
#include "runtime/machine.hpp"
#include "runtime/mailbox.hpp"
#include "runtime/partition.hpp"
#include "volume/decompose.hpp"
#include "volume/series.hpp"

namespace tvvr::pipeline {

// Host -> node: a node's part of one step. With `slices`, one message per z-slice (box is that
// slice); otherwise one message holding the voxels of the node's data box.
struct data_msg {
    int step = -1;  // index into the run's list of steps
    box3 box;
    std::vector<std::byte> bytes;  // slices and bricks: cut by the host
    io::aligned_buffer buffer;     // direct: the read buffer itself
    int piece = -1;                // direct: which piece of the step buffer (given back to the host)
    bool skipped = false;          // --on-error skip: the step could not be read; nothing follows
    std::span<const std::byte> voxels() const { return buffer ? buffer.span() : std::span<const std::byte>(bytes); }
};

// Node -> node within a group: a layer of the partial image (compositing) or a barrier token.
struct peer_msg {
    // `done` is a node's note to its own router that its steps are over (sent last, to itself).
    enum kind_t : std::uint8_t { piece, barrier, done } kind = piece;
    int step = -1;
    int round = 0;  // piece: compositing round; barrier: the stage it ends
    int from = -1;  // the sender's rank in the group
    std::vector<float> pixels;
};

// Node -> host: a finished span of the frame, a read buffer to give back, or the node's totals.
struct host_msg {
    // `skipped`: the host's note to its own collector that a step was skipped (--on-error skip).
    enum kind_t : std::uint8_t { frame_piece, buffer_back, node_done, skipped } kind = frame_piece;
    int step = -1;
    int from = -1;  // node id
    composite::pixel_span span;
    std::vector<float> pixels;
    double init_end = 0, raycast_end = 0, composite_end = 0, distributed = 0;
    io::aligned_buffer buffer;
    metrics::node_record totals;
    std::uint64_t composite_bytes = 0;  // node_done: bytes this node sent to its peers
    std::string message;                // skipped: why
};

// Everything a run's coroutines read; built before the machine starts, never written after.
struct run_plan {
    const series* input = nullptr;
    options opt;
    std::vector<int> steps;  // series step of each frame, in order
    runtime::partition part{1, 1};
    decomposition decomp;    // of the volume into one group's bricks
    value_range range;
    render::transfer_function tf;
    int window = 2;               // steps a node works on at once
    std::size_t data_capacity = 1;  // data inbox, in messages
    std::chrono::steady_clock::time_point t0;

    double since_start(std::chrono::steady_clock::time_point t) const {
        return std::chrono::duration<double>(t - t0).count();
    }
    double now() const { return since_start(std::chrono::steady_clock::now()); }
    render::camera camera_for(int frame) const;
    // Messages a node of this plan receives per step on its peer inbox.
    int peer_messages_per_step(int rank) const;
    std::vector<int> frames_of_group(int group) const;
};

// The mailboxes of a run, owned by animate() and outliving the machine's run.
struct mailboxes {
    std::vector<std::unique_ptr<runtime::mailbox<data_msg>>> data;  // per node
    std::vector<std::unique_ptr<runtime::mailbox<peer_msg>>> peer;  // per node
    std::unique_ptr<runtime::mailbox<host_msg>> host;
    void close_all();
};

// What the host measures; written on the host thread only, read after the run.
struct host_totals {
    std::vector<metrics::frame_record> frames;
    std::vector<metrics::node_record> nodes;
    int max_in_flight = 0;
    std::vector<std::pair<int, std::string>> skipped;  // series step, the error
    std::uint64_t composite_bytes = 0;
};

// The host's reads, one step_spec per frame, in order.
std::vector<io::step_spec> read_plan(const run_plan& plan);
class frame_output;
asio::awaitable<void> host_main(runtime::machine& m, const run_plan& plan, mailboxes& boxes, io::read_ahead& ra,
                                host_totals& out, frame_output& frames);
asio::awaitable<void> node_main(runtime::machine& m, const run_plan& plan, mailboxes& boxes, int node);

}  // namespace tvvr::pipeline
