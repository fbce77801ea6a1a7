// The host: reads the steps through the I/O manager with read-ahead, distributes each to its
// group, and collects, assembles and writes the frames.
#include <algorithm>
#include <cassert>
#include <cmath>
#include <deque>
#include <limits>
#include <cstring>
#include <map>
#include <optional>
#include <type_traits>
#include <variant>

#include <asio/co_spawn.hpp>
#include <asio/this_coro.hpp>
#include <asio/thread_pool.hpp>
#include <asio/use_awaitable.hpp>

#include "common/memory.hpp"
#include "common/image.hpp"
#include "io/read_ahead.hpp"
#include "output/frame.hpp"
#include "pipeline/flow.hpp"
#include "pipeline/frame_output.hpp"
#include "runtime/local_scope.hpp"
#include "volume/bricked.hpp"

namespace tvvr::pipeline {
namespace {

// Host-local state: touched only by the host's coroutines (host_main, its collector), all on
// the host's thread, so it needs no locks. host_main owns it and outlives the collector.
struct host_state {
    runtime::machine& m;
    const run_context& run;
    const run_plan& plan;
    mailboxes& boxes;
    io::read_ahead& ra;
    host_totals& out;
    frame_output& frames;                          // used on the writer's thread only
    asio::thread_pool writer{1};                   // frame files, off the host's loop
    std::map<int, metrics::frame_record> started;  // frames read but not yet appeared (with their L)
    std::map<int, std::shared_ptr<const frame_view>> views;  // the same frames' views, for the writer
    int in_flight = 0;                             // frames read (or skipped) but not yet done
    // What each node holds (node_state::steps): step -> the L its part was cut for. Kept by the
    // rule the node follows (a step's part arrives, a frame's keep_from drops those below it),
    // so the host knows without asking which parts a frame's nodes still need.
    std::vector<std::map<int, int>> on_node;
    // direct: per step, the groups still to be sent their parts; the last one gets the read
    // buffers themselves, the others copies (direct runs do not regroup, so this is known).
    std::map<int, int> direct_sends_left;

    host_state(runtime::machine& m_, const run_context& r, mailboxes& b, io::read_ahead& ra_, host_totals& o, frame_output& f)
        : m(m_), run(r), plan(r.plan), boxes(b), ra(ra_), out(o), frames(f) {}
};

// What the host reads for one step: the whole step file, or (direct) one piece per brick.
io::step_spec spec_of(const run_plan& plan, int step) {
    const series& in = *plan.input;
    const step_file& f = in.steps[static_cast<std::size_t>(step)];
    io::step_spec spec;
    if (plan.flow.dist == distribution::direct) {
        // Each brick as stored: the voxels, or (a compressed store) its encoded bytes, which the
        // node that renders it decodes.
        for (int b = 0; b < in.bricked->decomp.size(); ++b) {
            const stored_brick w = in.bricked->where(step, b);
            spec.pieces.push_back({f.data, f.offset + w.offset, w.length});
        }
    } else {
        spec.pieces.push_back({f.data, f.offset, f.length});
    }
    return spec;
}

// Frames are written on a thread of their own: an EXR write, annotations and the movie's
// encoder take milliseconds that the host's event loop needs for I/O completions and distribution.
asio::awaitable<void> write_frame(frame_output& frames, const frame_view& view, const tvvr::image& img) {
    frames.write(view, img);
    co_return;
}
asio::awaitable<void> skip_in_output(frame_output& frames, int frame) {
    frames.skip(frame);
    co_return;
}

struct assembling {
    tvvr::image image;
    int pieces = 0;
    metrics::frame_record rec;
};

// Receives everything nodes send the host until every frame has appeared and every node has
// reported its totals. Never waits on anything but its inbox and the frame writer.
asio::awaitable<void> collector(host_state& hs) {
    const run_plan& plan = hs.plan;
    const run_context& run = hs.run;
    host_totals& out = hs.out;
    const int n = plan.frames();
    const int P = plan.flow.part.processors();
    const int w = plan.view.camera.width, h = plan.view.camera.height;
    std::map<int, assembling> open;
    int frames_done = 0, nodes_done = 0;
    while (frames_done < n || nodes_done < plan.flow.part.processors()) {
        host_msg received = co_await hs.boxes.host->receive();
        if (auto* back = std::get_if<buffer_back>(&received)) {
            hs.ra.give_back(std::move(back->buffer));
            continue;
        }
        if (auto* skip = std::get_if<skip_note>(&received)) {
            if (std::none_of(out.skipped.begin(), out.skipped.end(), [&](const auto& k) { return k.first == skip->step; }))
                out.skipped.emplace_back(skip->step, std::move(skip->why));
            if (plan.output.write_frames) co_await asio::co_spawn(hs.writer, skip_in_output(hs.frames, skip->frame), asio::use_awaitable);
            hs.started.erase(skip->frame);
            --hs.in_flight;
            ++frames_done;
            continue;
        }
        if (auto* done = std::get_if<node_done>(&received)) {
            out.nodes.push_back(done->totals);
            out.composite_bytes += done->composite_bytes;
            ++nodes_done;
            continue;
        }
        frame_span& msg = std::get<frame_span>(received);
        assembling& a = open[msg.frame];
        if (a.pieces == 0) {
            a.image = allocating("a frame being assembled", static_cast<std::uint64_t>(w) * static_cast<std::uint64_t>(h) * 16,
                                 [&] { return tvvr::image(w, h); });
            a.rec = hs.started.at(msg.frame);
            a.rec.init_end = a.rec.raycast_end = a.rec.composite_end = 0;
            a.rec.decode_end = std::numeric_limits<double>::quiet_NaN();
        }
        std::memcpy(a.image.rgba.data() + msg.span.begin * 4, msg.pixels.data(), msg.pixels.size() * sizeof(float));
        a.rec.init_end = std::max(a.rec.init_end, msg.init_end);
        a.rec.raycast_end = std::max(a.rec.raycast_end, msg.raycast_end);
        a.rec.composite_end = std::max(a.rec.composite_end, msg.composite_end);
        a.rec.distributed = std::max(a.rec.distributed, msg.distributed);
        a.rec.decode_end = std::fmax(a.rec.decode_end, msg.decode_end);  // NaN for nodes that decoded nothing
        if (++a.pieces < P / a.rec.partitions) continue;  // the frame's own group size

        metrics::frame_record rec = a.rec;
        rec.assembled = run.now();
        if (run.hooks.on_image) run.hooks.on_image(rec.frame, a.image);
        rec.written = std::numeric_limits<double>::quiet_NaN();
        tvvr::image img = std::move(a.image);
        if (plan.output.write_frames) {
            const auto view = hs.views.at(msg.frame);
            co_await asio::co_spawn(hs.writer, write_frame(hs.frames, *view, img), asio::use_awaitable);
            rec.written = run.now();
        }
        if (run.on_appear) run.on_appear(rec, std::move(img));
        const int frame = msg.frame;  // msg lives in `received`; erase after its last use
        open.erase(frame);
        hs.started.erase(frame);
        hs.views.erase(frame);
        out.frames.push_back(rec);
        --hs.in_flight;
        ++frames_done;
        if (run.on_frame) run.on_frame(frames_done, n);
    }
}


// Voxels outside [lo, hi]: the transfer function maps them to its ends (clipped). Masked voxels
// (NaN, infinities, and values <= 0 on the log scale) are counted apart, by the nodes.
// Compared in the data's type: VTK writes a float array's RangeMax to 11 digits, a little off the
// float voxel it was taken from, which rounded to float is that voxel again (not clipped).
// On the host's path from each read to its distribution, so written to vectorize: no branches,
// and blocks of 4096 voxels counted in 32 bits (the scalar loop with a branch per voxel took
// 14 % of a 16-step run's CPU time, more than the ray cast of a node).
template <class T>
std::uint64_t outside_typed(std::span<const std::byte> v, value_range r, render::value_scale scale) {
    // Integers compare exactly in double; floats in their own type, the range's ends rounded to it
    // (clamped first: a double beyond the float range does not convert).
    using C = std::conditional_t<std::is_floating_point_v<T>, T, double>;
    constexpr double lim = std::numeric_limits<C>::max();
    const C lo = static_cast<C>(std::clamp(r.lo, -lim, lim)), hi = static_cast<C>(std::clamp(r.hi, -lim, lim));
    // On the log scale values <= 0 are masked; the others below lo clip.
    const C floor = scale == render::value_scale::log ? C(0) : -std::numeric_limits<C>::max();
    std::uint64_t n = 0;
    const std::size_t count = v.size() / sizeof(T);
    for (std::size_t i0 = 0; i0 < count; i0 += 4096) {
        const std::size_t i1 = std::min(count, i0 + 4096);
        std::uint32_t m = 0;
        for (std::size_t i = i0; i < i1; ++i) {
            T x;
            std::memcpy(&x, v.data() + i * sizeof(T), sizeof(T));
            const auto d = static_cast<C>(x);
            // NaN and infinities are counted by the nodes: |d| <= max is false for both.
            m += static_cast<std::uint32_t>((d < lo) | (d > hi)) & static_cast<std::uint32_t>(std::abs(d) <= lim) &
                 static_cast<std::uint32_t>(d > floor);
        }
        n += m;
    }
    return n;
}
std::uint64_t count_clipped(std::span<const std::byte> v, scalar_type t, value_range r, render::value_scale scale) {
    return visit_scalar(t, [&](auto x) { return outside_typed<decltype(x)>(v, r, scale); });
}

// A step the host has read and keeps while frames need it (the frames' steps increase, so the
// steps held are the last one or two read, and each is released after the last frame that shows
// it is distributed).
// Not direct, the step's one read buffer moves into `whole`, which the host shares with the nodes
// (bricks: each reads its data box out of it) and gives back to the pool when the last holder
// lets go, on the host or a node (shared_step::release).
struct held_step {
    int step = -1;
    io::step_data data;                  // the read's times; direct: the read buffers, one a brick
    std::shared_ptr<shared_step> whole;  // not direct: the step's voxels
    std::string unreadable;              // --on-error skip: why it could not be read or decoded
    double clipped = std::numeric_limits<double>::quiet_NaN();  // voxels outside its range (not direct)
    std::span<const std::byte> voxels() const { return whole->voxels(); }
};

// The host lets go of a step: its read buffers go back to the pool, the shared one only when no
// node holds a view of it any more (the last node to let go sends it back instead).
void let_go(io::read_ahead& ra, held_step& h) {
    for (auto& b : h.data.pieces) ra.give_back(std::move(b));
    h.data.pieces.clear();
    if (h.whole && h.whole->release() && h.whole->read.size() > 0) ra.give_back(std::move(h.whole->read));
    h.whole.reset();
}

// The first step any frame after position `frame` shows: a node (and the host) may drop what it
// holds of the steps below it.
int keep_from_after(const run_plan& plan, int frame) {
    return frame + 1 < plan.frames() ? plan.point(frame + 1).step0 : std::numeric_limits<int>::max();
}

// The host's mirror of node `node` after a frame message with `keep_from`: the node's rule.
void mirror_drop(host_state& hs, int node, int keep_from) {
    auto& held = hs.on_node[static_cast<std::size_t>(node)];
    held.erase(held.begin(), held.lower_bound(keep_from));
}

// Tells every node of the frame's group (under `part`, the frame's L) that the frame is skipped,
// and the collector too.
asio::awaitable<void> skip_frame(host_state& hs, runtime::partition part, int frame, int step, std::string why) {
    const int group = part.group_for_frame(frame);
    const int keep_from = keep_from_after(hs.plan, frame);
    for (int r = 0; r < part.group_size(); ++r) {
        const int node = part.node_of(group, r);
        co_await hs.boxes.data[static_cast<std::size_t>(node)]->send(data_msg{frame_skipped{frame, part.groups(), keep_from}});
        mirror_drop(hs, node, keep_from);
    }
    co_await hs.boxes.host->send(host_msg{skip_note{frame, step, std::move(why)}});
}

// Step `h` for the nodes of `group` (under `part`) that do not hold their part of it under this
// L yet: each node's data box cut out of it (bricks) or the node's brick's read buffer (direct:
// moved to the last group that shows the step, copied for the others), added to `parts` (by
// rank) to ride in the frame message; with slices every slice is sent now, before it. Returns
// when the last slice is admitted to its node's inbox.
asio::awaitable<void> send_step(host_state& hs, runtime::partition part, int group, held_step& h,
                                std::vector<std::vector<step_part>>& parts) {
    const run_plan& plan = hs.plan;
    mailboxes& boxes = hs.boxes;
    const series& in = *plan.input;
    const int gs = part.group_size();
    const int L = part.groups();
    auto node_of = [&](int r) { return static_cast<std::size_t>(part.node_of(group, r)); };
    std::vector<int> ranks;  // the ranks that lack it
    for (int r = 0; r < gs; ++r) {
        auto& held = hs.on_node[node_of(r)];
        const auto it = held.find(h.step);
        if (it == held.end() || it->second != L) ranks.push_back(r);
    }
    if (ranks.empty()) co_return;
    for (int r : ranks) hs.on_node[node_of(r)][h.step] = L;

    if (plan.flow.dist == distribution::direct) {
        // One group size and the group's nodes always take the same frames: all or none lack it.
        assert(static_cast<int>(ranks.size()) == gs);
        const bool last = --hs.direct_sends_left.at(h.step) == 0;
        for (int r = 0; r < gs; ++r) {
            io::aligned_buffer& piece = h.data.pieces[static_cast<std::size_t>(r)];
            io::aligned_buffer buffer;
            if (last) {
                buffer = std::move(piece);
            } else {
                buffer = io::aligned_buffer(piece.size());
                std::memcpy(buffer.data(), piece.data(), piece.size());
            }
            parts[static_cast<std::size_t>(r)].push_back(
                step_part{h.step, in.bricked->bricks[static_cast<std::size_t>(r)].box, std::move(buffer), last, nullptr});
        }
        if (last) h.data.pieces.clear();
        co_return;
    }

    if (plan.flow.dist == distribution::bricks) {
        // A view of the whole step each: the nodes read their boxes out of it in their inits.
        const decomposition& decomp = plan.decomp_for(gs);
        for (int r : ranks) {
            h.whole->hold();
            parts[static_cast<std::size_t>(r)].push_back(step_part{h.step, decomp.data_box(r), {}, false, h.whole});
        }
    } else {  // slices: every z-slice to every node, as the paper's broadcast did
        const std::size_t slice_bytes = static_cast<std::size_t>(in.dims.x * in.dims.y) * scalar_size(in.type);
        const std::span<const std::byte> voxels = h.voxels();
        for (std::int64_t z = 0; z < in.dims.z; ++z) {
            const auto slice = voxels.subspan(static_cast<std::size_t>(z) * slice_bytes, slice_bytes);
            for (int r : ranks) {
                io::aligned_buffer copy(slice.size());
                std::memcpy(copy.data(), slice.data(), slice.size());
                co_await boxes.data[node_of(r)]->send(
                    data_msg{step_slice{h.step, L, box3{{0, 0, z}, {in.dims.x, in.dims.y, z + 1}}, std::move(copy)}});
            }
        }
    }
}

// Sends one frame to its group: with slices first the slices of its steps that the group's
// nodes do not hold, then the frame message to each node, carrying (bricks, direct) the parts of
// its steps that node lacks. Returns when the last node of the group has the frame admitted to
// its inbox (the frame's "distributed" moment).
asio::awaitable<void> distribute(host_state& hs, runtime::partition part, int frame, std::shared_ptr<const frame_view> view,
                                 held_step& first, held_step* second) {
    const int group = part.group_for_frame(frame);
    std::vector<std::vector<step_part>> parts(static_cast<std::size_t>(part.group_size()));
    co_await send_step(hs, part, group, first, parts);
    if (second) co_await send_step(hs, part, group, *second, parts);
    const int keep_from = keep_from_after(hs.plan, frame);
    for (int r = 0; r < part.group_size(); ++r) {
        const int node = part.node_of(group, r);
        co_await hs.boxes.data[static_cast<std::size_t>(node)]->send(
            data_msg{frame_msg{frame, part.groups(), view, keep_from, std::move(parts[static_cast<std::size_t>(r)])}});
        mirror_drop(hs, node, keep_from);
    }
}

}  // namespace

std::vector<io::step_spec> read_plan(const run_plan& plan) {
    std::vector<io::step_spec> specs;
    for (int st : plan.read_steps) specs.push_back(spec_of(plan, st));
    return specs;
}

asio::awaitable<void> host_main(runtime::machine& m, const run_context& run, mailboxes& boxes, io::read_ahead& ra,
                                host_totals& out, frame_output& frames) {
    const run_plan& plan = run.plan;
    host_state hs(m, run, boxes, ra, out, frames);
    // The collector refers to hs; the scope makes this coroutine wait for it.
    runtime::local_scope scope(co_await asio::this_coro::executor);
    scope.spawn(m, runtime::host_id, collector(hs));

    std::exception_ptr failure;
    try {
        const int n = plan.frames();
        const int P = plan.flow.part.processors();
        int L = plan.flow.part.groups();
        std::deque<held_step> held;
        int steps_taken = 0;  // steps taken from the read-ahead
        std::shared_ptr<const frame_view> last_view;
        hs.on_node.resize(static_cast<std::size_t>(P));
        if (plan.flow.dist == distribution::direct) {  // the groups that show each step
            std::map<int, std::vector<bool>> groups_of;
            for (int f = 0; f < n; ++f) {
                const frame_point& p = plan.point(f);
                for (int st : {p.step0, p.step1}) {
                    auto& g = groups_of[st];
                    g.resize(static_cast<std::size_t>(L));
                    g[static_cast<std::size_t>(plan.flow.part.group_for_frame(f))] = true;
                }
            }
            for (const auto& [st, g] : groups_of) hs.direct_sends_left[st] = static_cast<int>(std::count(g.begin(), g.end(), true));
        }
        auto find_held = [&](int step) -> held_step& {
            for (auto& h : held)
                if (h.step == step) return h;
            throw std::logic_error("host: step " + std::to_string(step) + " is not held");
        };
        for (int frame = 0; frame < n; ++frame) {
            if (m.stop_requested()) throw runtime::stopped{};
            if (run.regroup && plan.may_regroup()) {
                const int next = run.regroup(frame, L, out.frames);
                if (std::find(plan.flow.allowed_L.begin(), plan.flow.allowed_L.end(), next) == plan.flow.allowed_L.end())
                    throw std::logic_error("regroup: L = " + std::to_string(next) + " is not one this run allows");
                L = next;
            }
            const runtime::partition part(P, L);
            const frame_point& point = plan.point(frame);
            // Read up to the last step this frame shows; each step once, in order.
            while (held.empty() || held.back().step < point.step1) {
                held_step h;
                h.step = plan.read_steps[static_cast<std::size_t>(steps_taken)];
                ++steps_taken;  // taken from the read-ahead, read or not
                try {
                    h.data = co_await ra.next();
                    if (plan.flow.dist != distribution::direct) {
                        // The voxels in native byte order: the read buffer itself, or (gunzip, byte
                        // swap) a decoded copy; tvvr::error naming the file when they are not what
                        // the header promised.
                        h.whole = std::make_shared<shared_step>();
                        h.whole->read = std::move(h.data.pieces[0]);
                        h.data.pieces.clear();
                        h.whole->decoded = decode_read(*plan.input, h.step, h.whole->read.span());
                        frame_point on_step;
                        on_step.step0 = on_step.step1 = h.step;
                        h.clipped = static_cast<double>(count_clipped(h.voxels(), plan.input->type, plan.range_of(on_step), plan.view.tf.scale));
                    }
                } catch (const tvvr::error& e) {
                    if (!plan.io.skip_unreadable_steps) throw;
                    h.unreadable = e.what();
                    let_go(ra, h);
                }
                held.push_back(std::move(h));
            }
            held_step& first = find_held(point.step0);
            held_step* second = point.blends() ? &find_held(point.step1) : nullptr;
            const held_step* bad = !first.unreadable.empty() ? &first : second && !second->unreadable.empty() ? second : nullptr;
            if (bad) {
                ++hs.in_flight;
                co_await skip_frame(hs, part, frame, bad->step, bad->unreadable);
            } else {
                metrics::frame_record rec;
                rec.frame = point.number;
                rec.step = point.nearest_step();
                rec.weight = point.weight;
                rec.group = part.group_for_frame(frame);
                rec.partitions = L;
                // The read of the frame's last step: when the frame could start.
                const held_step& last_read = second ? *second : first;
                rec.read_start = run.since_start(first.data.read_start);
                rec.read_end = run.since_start(last_read.data.read_end);
                rec.time = plan.line.physical_times ? point.time
                           : point.blends()     ? std::numeric_limits<double>::quiet_NaN()
                                                : plan.input->time_of(point.step0).value_or(std::numeric_limits<double>::quiet_NaN());
                const value_range range = plan.range_of(point);
                rec.range_lo = range.lo;
                rec.range_hi = range.hi;
                rec.range_per_step = plan.range.mode == range_mode::per_step;
                rec.clipped = (point.nearest_step() == first.step ? first : *second).clipped;
                hs.started[frame] = rec;
                auto view = make_view(plan, frame, last_view.get());
                last_view = view;
                if (plan.output.write_frames) hs.views[frame] = view;
                // In flight: this frame, the steps read ahead of it, and the frames not yet appeared.
                ++hs.in_flight;
                out.max_in_flight = std::max(out.max_in_flight, hs.in_flight + (ra.steps_read() - steps_taken));
                co_await distribute(hs, part, frame, std::move(view), first, second);
            }
            // Steps no later frame shows go back to the pool.
            const int keep_from = keep_from_after(plan, frame);
            while (!held.empty() && held.front().step < keep_from) {
                let_go(ra, held.front());
                held.pop_front();
            }
        }
        // The nodes do not know which frames are theirs (a regrouping run decides as it goes).
        for (auto& box : boxes.data) co_await box->send(data_msg{frames_over{}});
    } catch (...) {
        failure = std::current_exception();
    }
    if (failure) m.stop_with(runtime::host_id, failure);  // `stopped` only confirms the stop
    co_await scope.join();
    if (failure) ra.cancel();
    co_await ra.idle();  // no read may be in flight when the I/O manager goes
    hs.writer.join();
}

}  // namespace tvvr::pipeline
