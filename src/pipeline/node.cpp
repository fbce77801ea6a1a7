// A rendering node: receives its part of each of its group's frames, then runs one coroutine per
// frame through init, ray casting, compositing with its group, and delivery to the host.
#include <algorithm>
#include <cassert>
#include <cstring>
#include <map>
#include <memory>
#include <new>
#include <optional>
#include <utility>
#include <span>
#include <variant>

#include <asio/this_coro.hpp>

#include "runtime/local_scope.hpp"
#include "runtime/local_semaphore.hpp"

#include "common/image.hpp"
#include "common/memory.hpp"
#include "composite/visibility.hpp"
#include "pipeline/flow.hpp"
#include "render/brick.hpp"
#include "volume/bricked.hpp"

namespace tvvr::pipeline {
namespace {

using clock = std::chrono::steady_clock;
using metrics::stage;

// The frame a peer piece or barrier belongs to (-1 for the done note).
int frame_of_peer(const peer_msg& m) {
    if (const auto* p = std::get_if<peer_piece>(&m)) return p->frame;
    if (const auto* b = std::get_if<peer_barrier>(&m)) return b->frame;
    return -1;
}

// The frame a data message belongs to (-1 for a step's part and the end).
int frame_of_data(const data_msg& m) {
    if (const auto* f = std::get_if<frame_msg>(&m)) return f->frame;
    if (const auto* k = std::get_if<frame_skipped>(&m)) return k->frame;
    return -1;
}

// A step's voxels of this node's data box (native byte order, the series' type), held from the
// step's first frame on this node to its last. Shared by the node's map and the frame tasks that
// have not yet made their brick of it.
struct step_voxels {
    io::aligned_buffer bytes;
    bool pooled = false;  // direct: a buffer of the host's read-ahead pool, given back when let go
    std::shared_ptr<shared_step> whole;  // bricks: the step it is a view of (bytes empty)
};

// The voxels of `box` in a step's part: a view into the whole step (bricks), or the part's own
// bytes, which hold just the box (slices, direct, tvvr explore's cuts).
render::voxel_view view_of(const step_voxels& v, const box3& box, dims3 dims, std::size_t elem) {
    if (!v.whole) return {v.bytes.span(), box.extent(0), box.extent(0) * box.extent(1)};
    const std::int64_t row = dims.x, plane = dims.x * dims.y;
    const auto at = static_cast<std::size_t>(box.lo[0] + box.lo[1] * row + box.lo[2] * plane) * elem;
    const std::span<const std::byte> all = v.whole->voxels();
    if (at > all.size()) throw std::logic_error("a brick's view starts past the end of its step");
    return {all.subspan(at), row, plane};
}

// What a brick was made of: a frame with the same key renders the brick again.
struct brick_key {
    int step0 = -1, step1 = -1;
    float weight = 0;
    int partitions = 0;
    double lo = 0, hi = 0;  // the range init normalised by (tvvr explore changes it view by view)
    bool operator==(const brick_key&) const = default;
};

// Node-local state: touched only by this node's coroutines, all on this node's thread.
struct node_state {
    runtime::machine& m;
    const run_context& run;
    const run_plan& plan;
    mailboxes& boxes;
    int node;
    metrics::node_record totals;
    std::uint64_t composite_bytes = 0;

    // Peer messages by frame; a frame's task takes the one it needs next, in its own order.
    struct slot {
        std::unique_ptr<runtime::mailbox<peer_msg>> box;
        std::vector<peer_msg> early;  // arrived before they were wanted
    };
    std::map<int, slot> slots;
    // The steps this node holds its part of, by series step, with the L it was cut for; the host
    // keeps a mirror of it (host_state::on_node) by the same rule: a part arrives, a frame's
    // keep_from drops the steps below it.
    struct held_step {
        int partitions = 0;
        std::shared_ptr<step_voxels> voxels;
    };
    std::map<int, held_step> steps;
    // Bricks kept from frame to frame: init reuses their memory (no fresh page faults). A spare
    // that `kept` still points to is in use.
    std::vector<std::shared_ptr<render::brick>> spare;
    // The brick of this node's latest frame that made one, after its init, and what it was made
    // of: a frame that shows the same (a still volume's orbit, frames between the same two steps
    // with nearest) renders it again. Dropped when the next frame that makes a brick starts, so
    // a node holds no more bricks than its window.
    std::shared_ptr<const render::brick> kept;
    brick_key kept_key;  // of the latest frame task spawned (its init runs before the next one's)
    // Partial images kept from frame to frame likewise (render_brick clears them).
    std::vector<tvvr::image> spare_images;
    // The blend of a frame between two steps, kept from frame to frame likewise (init copies it
    // into the brick, so one serves every frame task in turn; aligned for the blend's vectors).
    io::aligned_buffer blend;
    bool peers_closed = false;  // the peer inbox closed: the run is stopping
    // A frame's peer messages for this node, +1, in the largest of its possible groups: a peer's
    // piece may arrive before this node has the frame's data (and so its L), and the router
    // never waits.
    std::size_t slot_capacity;
    // Steps this node works on at once (dataflow: plan.flow.window; lockstep: 1).
    runtime::local_semaphore window;

    static std::size_t capacity_of(const run_plan& p, int node) {
        int most = 0;
        for (int l : p.flow.allowed_L) {
            const runtime::partition part(p.flow.part.processors(), l);
            most = std::max(most, p.peer_messages_per_frame(part.group_size(), part.rank_of(node)));
        }
        return static_cast<std::size_t>(most) + 1;
    }

    node_state(runtime::machine& m_, const run_context& r, mailboxes& b, int n, asio::any_io_executor ex)
        : m(m_),
          run(r),
          plan(r.plan),
          boxes(b),
          node(n),
          slot_capacity(capacity_of(r.plan, n)),
          window(ex, r.plan.flow.window) {
        totals.node = n;
        totals.group = r.plan.flow.part.group_of(n);
    }

    slot& slot_of(int frame) {
        slot& s = slots[frame];
        if (!s.box) {
            s.box = std::make_unique<runtime::mailbox<peer_msg>>(slot_capacity);
            if (peers_closed) s.box->close();  // nothing will come: waiting would hang
        }
        return s;
    }

    // The run is stopping: wake every frame task that waits for a peer.
    void close_peers() {
        peers_closed = true;
        // A slot whose mailbox could not be allocated (bad_alloc in slot_of) has none: it died of
        // SIGSEGV here under ulimit -v.
        for (auto& [frame, s] : slots)
            if (s.box) s.box->close();
        window.close();
    }

    // The first peer message of `frame` of kind M for which `wanted` holds; others that arrive
    // first wait in the slot.
    template <class M, class Wanted>
    asio::awaitable<M> take(int frame, Wanted wanted) {
        slot& s = slot_of(frame);
        for (;;) {
            for (auto it = s.early.begin(); it != s.early.end(); ++it) {
                if (const M* m = std::get_if<M>(&*it); m && wanted(*m)) {
                    M got = std::get<M>(std::move(*it));
                    s.early.erase(it);
                    co_return got;
                }
            }
            peer_msg msg = co_await s.box->receive();
            if (frame_of_peer(msg) != frame)
                throw std::logic_error("peer message of frame " + std::to_string(frame_of_peer(msg)) +
                                       " in the slot of frame " + std::to_string(frame));
            s.early.push_back(std::move(msg));
        }
    }
    // The piece of compositing round `round` from rank `from`.
    asio::awaitable<peer_piece> take_piece(int frame, int round, int from) {
        co_return co_await take<peer_piece>(
            frame, [round, from](const peer_piece& p) { return p.round == round && p.from == from; });
    }

    // Group-wide barrier of the lockstep mode: everyone says it reached `stage_end`, then waits
    // for all the others (of the frame's group, under `part`, the frame's L).
    asio::awaitable<void> barrier(runtime::partition part, int frame, int stage_end) {
        const int gs = part.group_size();
        const int group = part.group_of(node), rank = part.rank_of(node);
        for (int r = 0; r < gs; ++r) {
            if (r == rank) continue;
            co_await boxes.peer[static_cast<std::size_t>(part.node_of(group, r))]->send(
                peer_msg{peer_barrier{frame, stage_end, rank}});
        }
        for (int i = 0; i < gs - 1; ++i)
            (void)co_await take<peer_barrier>(frame,
                                              [stage_end](const peer_barrier& b) { return b.stage == stage_end; });
    }

    // Counts [since, now) as computing in stage s. Callers time only code between two
    // suspension points (a co_await ends an interval and a new one starts after it), so no wait
    // is counted and, the node's coroutines sharing one thread, no two intervals overlap: the
    // sum is at most the node's lifetime, utilisation at most 1. The assert holds us to it.
    void add_busy(stage s, clock::time_point since) {
        const auto now = clock::now();
        assert(since >= last_busy_end_ && "a busy interval spans a wait or overlaps another");
        totals[s] += std::chrono::duration<double>(now - since).count();
        last_busy_end_ = now;
    }
    clock::time_point last_busy_end_{};
};

// Lets go of one reference to a step's part; the last one gives a pooled read buffer back to the
// host's read-ahead (direct). This node's thread; no suspension between the count and the send's
// start, so exactly one holder sees itself last.
// A view (bricks) counts as one holder of its shared step: the holder that lets go last, on any
// node or the host, gives the read buffer back (shared_step::release).
asio::awaitable<void> let_go(node_state& st, std::shared_ptr<step_voxels> v) {
    if (!v || v.use_count() != 1) co_return;
    if (v->pooled) co_await st.boxes.host->send(host_msg{buffer_back{std::move(v->bytes)}});
    else if (v->whole && v->whole->release()) co_await st.boxes.host->send(host_msg{buffer_back{std::move(v->whole->read)}});
}

// Moves every message of the peer inbox into the slot of its frame. Never waits on anything but
// the inbox (the slots are sized for a frame's messages), so it cannot hold a peer back.
// Ends on the peers_done note the node sends itself once all its frame tasks have ended: no peer
// message for this node can come after that, since each is awaited by one of those tasks.
// However else it ends (the stop, or an error of its own: a receive, a slot or a send that
// cannot allocate), no message reaches a slot any more, so the slots and the window close: the
// frame tasks waiting in them, and the node's loop waiting for a permit, wake with `stopped`
// (a router that died of bad_alloc and closed nothing left its node, and the run, waiting for ever).
asio::awaitable<void> peer_router(node_state& st) {
    auto& inbox = *st.boxes.peer[static_cast<std::size_t>(st.node)];
    try {
        for (;;) {
            peer_msg msg = co_await inbox.receive();
            if (std::holds_alternative<peers_done>(msg)) break;
            if (st.node == st.run.hooks.router_fails_on) throw std::bad_alloc();
            const int frame = frame_of_peer(msg);
            co_await st.slot_of(frame).box->send(std::move(msg));
        }
    } catch (...) {
        st.close_peers();
        throw;
    }
}

// One frame on this node: init, ray cast, composite, deliver. `a` and `b` are the parts of the
// frame's steps (b only when it blends), both null when it renders the node's kept brick again.
// `decoded`: when this node finished decoding the frame's compressed parts, if it decoded any.
asio::awaitable<void> frame_task(node_state& st, runtime::partition part, int frame, std::shared_ptr<const frame_view> view,
                                 std::shared_ptr<step_voxels> a, std::shared_ptr<step_voxels> b, clock::time_point received,
                                 std::optional<clock::time_point> decoded) {
    // The permit goes back however the task ends, so the node's main loop never waits on a
    // frame that died.
    struct permit {
        runtime::local_semaphore& w;
        ~permit() { w.release(); }
    } held{st.window};
    const run_plan& plan = st.plan;
    const series& in = *plan.input;
    const int gs = part.group_size();
    const int group = part.group_of(st.node), rank = part.rank_of(st.node);
    const decomposition& decomp = plan.decomp_for(gs);
    const bool lockstep = plan.flow.sync == sync_mode::lockstep;
    frame_span report;
    report.distributed = st.run.since_start(received);
    if (decoded) report.decode_end = st.run.since_start(*decoded);

    if (frame == st.run.hooks.inject_failure_at && rank == 0)
        throw std::runtime_error("injected failure at frame " + std::to_string(view->point.number));

    // A frame that starts after the stop does no work: with many nodes and large images, each
    // node's init and its partial image (16 B a pixel, allocated and cleared) kept a stopped
    // run alive for seconds.
    if (st.m.stop_requested()) throw runtime::stopped{};

    // init
    auto t = clock::now();
    std::shared_ptr<const render::brick> brick;
    if (!a) {  // the same voxels as the node's previous frame: its brick stands
        if (!st.kept) throw std::logic_error("frame " + std::to_string(frame) + ": no brick kept to render again");
        brick = st.kept;
    } else {
        st.kept.reset();
        std::shared_ptr<render::brick> fresh;
        for (auto it = st.spare.begin(); it != st.spare.end(); ++it)
            if (it->use_count() == 1) {
                fresh = std::move(*it);
                st.spare.erase(it);
                break;
            }
        if (!fresh) fresh = std::make_shared<render::brick>();
        const box3 box = decomp.data_box(rank);
        const std::size_t elem = scalar_size(in.type);
        render::voxel_view voxels = view_of(*a, box, in.dims, elem);
        scalar_type type = in.type;
        if (b) {  // between two steps: their voxels blended, on this node's part, row by row
            type = blend_type(in.type);
            const std::size_t out_elem = scalar_size(type);
            const auto sx = static_cast<std::size_t>(box.extent(0));
            const std::size_t bytes = static_cast<std::size_t>(box.count()) * out_elem;
            if (st.blend.capacity() < bytes) st.blend = io::aligned_buffer(bytes);
            st.blend.resize(bytes);
            const render::voxel_view vb = view_of(*b, box, in.dims, elem);
            std::size_t out_at = 0;
            for (std::int64_t z = 0; z < box.extent(2); ++z)
                for (std::int64_t y = 0; y < box.extent(1); ++y, out_at += sx * out_elem) {
                    const auto ra = static_cast<std::size_t>(z * voxels.plane_stride + y * voxels.row_stride) * elem;
                    const auto rb = static_cast<std::size_t>(z * vb.plane_stride + y * vb.row_stride) * elem;
                    blend_voxels(voxels.bytes.subspan(ra, sx * elem), vb.bytes.subspan(rb, sx * elem), in.type,
                                 view->point.weight, st.blend.span().subspan(out_at, sx * out_elem));
                }
            voxels = {st.blend.span(), box.extent(0), box.extent(0) * box.extent(1)};
        }
        render::init_brick(*fresh, voxels, type, box, decomp.cores[static_cast<std::size_t>(rank)], in.dims,
                           view->range, render::voxel_order::linear, view->tf.scale);
        st.totals.nonfinite_voxels += fresh->nonfinite;
        st.kept = fresh;
        st.spare.push_back(fresh);  // back to the spares once this task and `kept` let go
        brick = std::move(fresh);
    }
    st.add_busy(stage::init, t);
    report.init_end = st.run.now();
    // The voxels are in the brick now; a step no longer held goes back (direct: to the host's pool).
    co_await let_go(st, std::move(a));
    co_await let_go(st, std::move(b));
    if (lockstep) co_await st.barrier(part, frame, 0);

    // ray cast
    if (st.m.stop_requested()) throw runtime::stopped{};
    t = clock::now();
    const render::camera& cam = view->camera;
    tvvr::image partial;
    if (!st.spare_images.empty()) {
        partial = std::move(st.spare_images.back());
        st.spare_images.pop_back();
    }
    // The machine's stop flag reaches the ray caster, which looks at it once per row: a stop
    // (SIGINT, another node's error) ends a long frame within a row's time, not the frame's.
    render::render_options ro = plan.view.render;
    ro.stop = &st.m.stop_flag();
    ro.preint = view->preint.get();
    const render::render_stats cast = render::render_brick(*brick, cam, view->tf, ro, partial);
    brick.reset();
    if (cast.stopped) throw runtime::stopped{};  // the image is incomplete: nothing of it goes on
    st.add_busy(stage::raycast, t);
    report.raycast_end = st.run.now();
    if (lockstep) co_await st.barrier(part, frame, 1);

    // composite: the same schedule on every node of the group (same view, same order)
    t = clock::now();
    composite::pixel_span owned{0, static_cast<std::int64_t>(partial.pixels())};
    if (gs > 1) {
        const std::vector<int> order = composite::visibility_order(decomp, {cam.ortho, cam.eye, cam.forward});
        const composite::schedule sched =
            composite::make_schedule(plan.flow.compositor, order, static_cast<std::int64_t>(partial.pixels()));
        const composite::rank_plan& mine = sched.ranks[static_cast<std::size_t>(rank)];
        for (int r = 0; r < static_cast<int>(mine.rounds.size()); ++r) {
            const composite::round_plan& round = mine.rounds[static_cast<std::size_t>(r)];
            for (const composite::send_step& send : round.sends) {
                peer_piece piece{frame, r, rank,
                                 allocating("a piece of a partial image", 16 * static_cast<std::uint64_t>(send.span.size()),
                                            [&] { return composite::pack(partial, send.span); })};
                st.composite_bytes += piece.pixels.size() * sizeof(float);
                // A full peer inbox is a wait, not compositing.
                st.add_busy(stage::composite, t);
                co_await st.boxes.peer[static_cast<std::size_t>(part.node_of(group, send.to))]->send(
                    peer_msg{std::move(piece)});
                t = clock::now();
            }
            for (const composite::receive_step& recv : round.receives) {
                // Waiting here is not busy time: the node is free to run another frame meanwhile.
                st.add_busy(stage::composite, t);
                peer_piece piece = co_await st.take_piece(frame, r, recv.from);
                t = clock::now();
                composite::blend_received(partial, recv, piece.pixels);
            }
        }
        owned = mine.owned;
    }
    st.add_busy(stage::composite, t);
    report.composite_end = st.run.now();
    if (lockstep) co_await st.barrier(part, frame, 2);
    st.slots.erase(frame);

    // deliver
    t = clock::now();
    report.frame = frame;
    report.from = st.node;
    report.span = owned;
    report.pixels = allocating("a node's part of a frame", 16 * static_cast<std::uint64_t>(owned.size()),
                               [&] { return composite::pack(partial, owned); });
    st.spare_images.push_back(std::move(partial));
    // Deliver's own work is packing its span; waiting for room in the host's inbox (a host busy
    // writing frames) is not: counting it once made utilisation 110-137% with --format both.
    st.add_busy(stage::deliver, t);
    co_await st.boxes.host->send(host_msg{std::move(report)});
}

// Fills `dst` (the voxels of `box`) with the rows of one z-slice that fall inside it.
void keep_slice_part(io::aligned_buffer& dst, const box3& box, const step_slice& slice, dims3 dims,
                     std::size_t elem) {
    const std::int64_t z = slice.box.lo[2];
    const std::size_t row = static_cast<std::size_t>(box.extent(0)) * elem;
    const std::span<const std::byte> src = slice.bytes.span();
    for (std::int64_t y = box.lo[1]; y < box.hi[1]; ++y) {
        const std::size_t from = (static_cast<std::size_t>(y) * static_cast<std::size_t>(dims.x) + static_cast<std::size_t>(box.lo[0])) * elem;
        const std::size_t to = (static_cast<std::size_t>(z - box.lo[2]) * static_cast<std::size_t>(box.extent(1)) +
                                static_cast<std::size_t>(y - box.lo[1])) * row;
        std::memcpy(dst.data() + to, src.data() + from, row);
    }
}

}  // namespace

asio::awaitable<void> node_main(runtime::machine& m, const run_context& run, mailboxes& boxes, int node) {
    const auto ex = co_await asio::this_coro::executor;
    node_state st(m, run, boxes, node, ex);
    const run_plan& plan = run.plan;
    // The router and the frame tasks refer to st; the scopes make this coroutine wait for all of
    // them, however it ends, so st outlives them.
    runtime::local_scope router(ex), scope(ex);
    std::exception_ptr failure;
    const bool peers = plan.flow.part.processors() / plan.flow.allowed_L.front() > 1;  // in some group of 2 or more
    if (peers) router.spawn(m, node, peer_router(st));
    // Start-up: fault in one brick's buffers now, while the host reads the first step, instead
    // of in the first step's init (24 MiB of fresh pages for 128^3 on one node).
    if (plan.decomps.count(plan.flow.part.group_size()) != 0) {
        auto b = std::make_shared<render::brick>();
        render::prepare_brick(*b, plan.decomp_for(plan.flow.part.group_size()).data_box(plan.flow.part.rank_of(node)));
        st.spare.push_back(std::move(b));
    }
    try {
        auto& inbox = *boxes.data[static_cast<std::size_t>(node)];
        const std::size_t elem = scalar_size(plan.input->type);
        const bool decoding = plan.flow.dist == distribution::direct && plan.input->bricked && plan.input->bricked->compressed();
        const int P = plan.flow.part.processors();
        int last = -1;
        // Keeps a step's part; returns the part it replaces (one cut for another L, which a frame
        // task may still hold), for let_go.
        auto keep = [&](int step, int L, io::aligned_buffer bytes, bool pooled, std::shared_ptr<shared_step> whole = nullptr) {
            auto& h = st.steps[step];
            h.partitions = L;
            return std::exchange(h.voxels, std::make_shared<step_voxels>(step_voxels{std::move(bytes), pooled, std::move(whole)}));
        };
        // After a frame has taken its steps: takes out those no later frame shows (outside
        // keep_from .. keep_to), for let_go.
        auto drop_outside = [&](int keep_from, int keep_to) {
            std::vector<std::shared_ptr<step_voxels>> gone;
            for (auto it = st.steps.begin(); it != st.steps.end();) {
                if (it->first >= keep_from && it->first <= keep_to) {
                    ++it;
                    continue;
                }
                gone.push_back(std::move(it->second.voxels));
                it = st.steps.erase(it);
            }
            return gone;
        };
        for (;;) {
            co_await st.window.acquire();
            // With slices the slices of the frame's steps this node lacks come first, then the frame.
            data_msg msg;
            auto t = clock::now();
            for (;;) {
                msg = co_await inbox.receive();
                t = clock::now();
                auto* first = std::get_if<step_slice>(&msg);
                if (!first) break;
                // Every slice of the step arrives, in z order; keep the rows of this node's data box.
                const runtime::partition part(P, first->partitions);
                const box3 box = plan.decomp_for(part.group_size()).data_box(part.rank_of(node));
                const int step = first->step, L = first->partitions;
                io::aligned_buffer mine(static_cast<std::size_t>(box.count()) * elem);
                const std::int64_t nz = plan.input->dims.z;
                for (std::int64_t z = 0; z < nz; ++z) {
                    if (z > 0) {
                        msg = co_await inbox.receive();
                        t = clock::now();
                    }
                    const step_slice* slice = std::get_if<step_slice>(&msg);
                    if (!slice || slice->step != step || slice->partitions != L || slice->box.lo[2] != z)
                        throw std::logic_error("a message other than slice " + std::to_string(z) + " of step " + std::to_string(step));
                    if (z >= box.lo[2] && z < box.hi[2]) keep_slice_part(mine, box, *slice, plan.input->dims, elem);
                    st.add_busy(stage::receive, t);
                }
                (void)keep(step, L, std::move(mine), false);  // slices are never pooled
            }
            if (std::holds_alternative<frames_over>(msg)) {
                st.window.release();
                break;
            }
            const int frame = frame_of_data(msg);
            // The host sends a node its frames in order (flow.hpp: why this cannot deadlock).
            if (frame <= last)
                throw std::logic_error("frame " + std::to_string(frame) + " after frame " + std::to_string(last));
            last = frame;
            if (const auto* skipped = std::get_if<frame_skipped>(&msg)) {  // the host could not read it; the group skips it
                st.totals.group = runtime::partition(P, skipped->partitions).group_of(node);
                for (auto& v : drop_outside(skipped->keep_from, skipped->keep_to)) co_await let_go(st, std::move(v));
                st.window.release();
                continue;
            }
            frame_msg& fm = std::get<frame_msg>(msg);
            const runtime::partition part(P, fm.partitions);
            st.totals.group = part.group_of(node);
            // direct from a compressed store: each part is this node's brick encoded; it is decoded
            // here, on the node that renders it, and the read buffer goes back to the host's pool
            // at once (the node keeps the voxels, as it keeps a raw store's read buffer).
            std::optional<clock::time_point> arrived, decoded;
            std::vector<io::aligned_buffer> encoded;  // read buffers to give back
            if (decoding && !fm.parts.empty()) {
                arrived = clock::now();
                st.add_busy(stage::receive, t);
                const auto td = clock::now();
                const int rank = part.rank_of(node);
                for (step_part& sp : fm.parts) {
                    io::aligned_buffer voxels(static_cast<std::size_t>(sp.box.count()) * elem);
                    decode_stored_brick(*plan.input, sp.step, rank, sp.bytes.span(), voxels.span());
                    if (sp.pooled) encoded.push_back(std::move(sp.bytes));
                    sp.bytes = std::move(voxels);
                    sp.pooled = false;
                }
                st.add_busy(stage::decode, td);
                decoded = clock::now();
                t = *decoded;
            }
            std::vector<std::shared_ptr<step_voxels>> gone;  // let go once the frame task holds its own
            for (step_part& sp : fm.parts) gone.push_back(keep(sp.step, fm.partitions, std::move(sp.bytes), sp.pooled, std::move(sp.whole)));
            const frame_point& point = fm.view->point;
            const brick_key key{point.step0, point.step1, point.weight, fm.partitions, fm.view->range.lo, fm.view->range.hi};
            std::shared_ptr<step_voxels> a, b;
            if (!(key == st.kept_key)) {
                auto take = [&](int step) {
                    const auto it = st.steps.find(step);
                    if (it == st.steps.end() || it->second.partitions != fm.partitions)
                        throw std::logic_error("frame " + std::to_string(frame) + ": step " + std::to_string(step) +
                                               " is not held under L = " + std::to_string(fm.partitions));
                    return it->second.voxels;
                };
                a = take(point.step0);
                if (point.blends()) b = take(point.step1);
                st.kept_key = key;
            }
            for (auto& v : drop_outside(fm.keep_from, fm.keep_to)) gone.push_back(std::move(v));
            st.add_busy(stage::receive, t);
            const auto received = arrived.value_or(clock::now());
            scope.spawn(m, node, frame_task(st, part, frame, std::move(fm.view), std::move(a), std::move(b), received, decoded));
            for (auto& v : gone) co_await let_go(st, std::move(v));
            for (auto& e : encoded) co_await st.boxes.host->send(host_msg{buffer_back{std::move(e)}});
        }
    } catch (...) {
        failure = std::current_exception();
    }
    if (failure) {
        m.stop_with(node, failure);  // `stopped` is not an error: it only confirms the stop
        st.close_peers();
    }
    co_await scope.join();
    if (peers && !failure) {
        try {
            co_await boxes.peer[static_cast<std::size_t>(node)]->send(peer_msg{peers_done{}});
        } catch (const runtime::stopped&) {
            failure = std::current_exception();  // the router ends by the stop instead
        }
    }
    co_await router.join();
    if (failure) co_return;

    co_await boxes.host->send(host_msg{node_done{node, st.totals, st.composite_bytes}});
}

}  // namespace tvvr::pipeline
