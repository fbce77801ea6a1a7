// The host: reads the steps through the I/O manager with read-ahead, distributes each to its
// group, and collects, assembles and writes the frames.
#include <cmath>
#include <cstring>
#include <map>

#include <asio/co_spawn.hpp>
#include <asio/this_coro.hpp>
#include <asio/thread_pool.hpp>
#include <asio/use_awaitable.hpp>

#include "common/image.hpp"
#include "io/read_ahead.hpp"
#include "output/frame.hpp"
#include "pipeline/flow.hpp"
#include "runtime/local_scope.hpp"
#include "volume/bricked.hpp"

namespace tvvr::pipeline {
namespace {

// What the host reads for one frame: the whole step file, or (direct) one piece per brick.
io::step_spec spec_of(const run_plan& plan, int frame) {
    const series& in = *plan.input;
    const step_file& f = in.steps[static_cast<std::size_t>(plan.step_of(frame))];
    io::step_spec spec;
    if (plan.dist == distribution::direct) {
        for (const brick_extent& b : in.bricked->bricks) spec.pieces.push_back({f.data, f.offset + b.offset, b.length});
    } else {
        spec.pieces.push_back({f.data, f.offset, f.length});
    }
    return spec;
}

// Frames are written on a thread of their own: an EXR write takes milliseconds that the host's
// event loop needs for I/O completions and distribution.
asio::awaitable<void> write_frame(const run_plan& plan, int frame, const tvvr::image& img) {
    const int step = plan.step_of(frame);
    output::frame_attributes attrs;
    attrs.time_step = step;
    attrs.frame_index = step;
    attrs.camera = plan.camera;
    attrs.source_file = plan.input->steps[static_cast<std::size_t>(step)].source.string();
    attrs.time = plan.input->time_of(step);
    attrs.time_units = plan.input->time_units;
    const auto& dir = plan.out_dir;
    if (plan.format != frame_format::png)
        output::write_exr(dir / output::frame_name(step, output::format::exr), img, attrs);
    if (plan.format != frame_format::exr)
        output::write_png(dir / output::frame_name(step, output::format::png), img, plan.background);
    co_return;
}

struct assembling {
    tvvr::image image;
    int pieces = 0;
    metrics::frame_record rec;
};

// Receives everything nodes send the host until every frame has appeared and every node has
// reported its totals. Never waits on anything but its inbox and the frame writer.
asio::awaitable<void> collector(const run_context& run, mailboxes& boxes, host_totals& out, io::read_ahead& ra,
                                asio::thread_pool& writer, std::map<int, metrics::frame_record>& started,
                                int& in_flight) {
    const run_plan& plan = run.plan;
    const int n = plan.frames();
    const int gs = plan.part.group_size();
    const int w = plan.camera.width, h = plan.camera.height;
    std::map<int, assembling> open;
    int frames_done = 0, nodes_done = 0;
    while (frames_done < n || nodes_done < plan.part.processors()) {
        host_msg msg = co_await boxes.host->receive();
        if (msg.kind == host_msg::buffer_back) {
            ra.give_back(std::move(msg.buffer));
            continue;
        }
        if (msg.kind == host_msg::skipped) {
            out.skipped.emplace_back(plan.step_of(msg.frame), std::move(msg.message));
            started.erase(msg.frame);
            --in_flight;
            ++frames_done;
            continue;
        }
        if (msg.kind == host_msg::node_done) {
            out.nodes.push_back(msg.totals);
            out.composite_bytes += msg.composite_bytes;
            ++nodes_done;
            continue;
        }
        assembling& a = open[msg.frame];
        if (a.pieces == 0) {
            a.image = tvvr::image(w, h);
            a.rec = started.at(msg.frame);
            a.rec.init_end = a.rec.raycast_end = a.rec.composite_end = 0;
        }
        std::memcpy(a.image.rgba.data() + msg.span.begin * 4, msg.pixels.data(), msg.pixels.size() * sizeof(float));
        a.rec.init_end = std::max(a.rec.init_end, msg.init_end);
        a.rec.raycast_end = std::max(a.rec.raycast_end, msg.raycast_end);
        a.rec.composite_end = std::max(a.rec.composite_end, msg.composite_end);
        a.rec.distributed = std::max(a.rec.distributed, msg.distributed);
        if (++a.pieces < gs) continue;

        metrics::frame_record rec = a.rec;
        rec.assembled = run.now();
        if (run.hooks.on_image) run.hooks.on_image(plan.step_of(msg.frame), a.image);
        rec.written = std::numeric_limits<double>::quiet_NaN();
        if (plan.write_frames) {
            tvvr::image img = std::move(a.image);
            co_await asio::co_spawn(writer, write_frame(plan, msg.frame, img), asio::use_awaitable);
            rec.written = run.now();
        }
        open.erase(msg.frame);
        started.erase(msg.frame);
        out.frames.push_back(rec);
        --in_flight;
        ++frames_done;
        if (run.on_frame) run.on_frame(frames_done, n);
    }
}

// The voxels of a whole step in native byte order, when the read buffer does not already hold
// them (gunzip, byte swap, a bricked store read whole); empty when it does. Throws tvvr::error
// naming the file when they are not what the header promised.
std::vector<std::byte> decode_if_needed(const run_plan& plan, int frame, const io::step_data& data) {
    const series& in = *plan.input;
    if (plan.dist == distribution::direct) return {};
    const int step = plan.step_of(frame);
    const step_file& f = in.steps[static_cast<std::size_t>(step)];
    std::vector<std::byte> decoded;
    std::uint64_t size = data.pieces[0].size();
    if (f.enc != encoding::raw || f.big_endian || f.components != 1 || f.component != 0 || in.bricked) {
        const auto raw = data.pieces[0].span();
        decoded = decode_step(in, step, std::vector<std::byte>(raw.begin(), raw.end()));
        size = decoded.size();
    }
    if (size != in.voxel_bytes())
        throw tvvr::error(f.source.string() + ": holds " + std::to_string(size) + " bytes of voxels, expected " +
                          std::to_string(in.voxel_bytes()));
    return decoded;
}

// Voxels outside [lo, hi]: the transfer function maps them to its ends (clipped). NaN and
// infinities are counted apart, by the nodes (rendered transparent).
template <class T>
std::uint64_t outside_typed(std::span<const std::byte> v, value_range r) {
    std::uint64_t n = 0;
    const std::size_t count = v.size() / sizeof(T);
    for (std::size_t i = 0; i < count; ++i) {
        T x;
        std::memcpy(&x, v.data() + i * sizeof(T), sizeof(T));
        const double d = static_cast<double>(x);
        n += (std::isfinite(d) && (d < r.lo || d > r.hi)) ? 1 : 0;  // NaN and infinities: counted by the nodes
    }
    return n;
}
std::uint64_t count_clipped(std::span<const std::byte> v, scalar_type t, value_range r) {
    switch (t) {
        case scalar_type::i8: return outside_typed<std::int8_t>(v, r);
        case scalar_type::u8: return outside_typed<std::uint8_t>(v, r);
        case scalar_type::i16: return outside_typed<std::int16_t>(v, r);
        case scalar_type::u16: return outside_typed<std::uint16_t>(v, r);
        case scalar_type::i32: return outside_typed<std::int32_t>(v, r);
        case scalar_type::u32: return outside_typed<std::uint32_t>(v, r);
        case scalar_type::f32: return outside_typed<float>(v, r);
        case scalar_type::f64: return outside_typed<double>(v, r);
    }
    return 0;
}

// Tells every node of the frame's group that the frame is skipped, and the collector too.
asio::awaitable<void> skip_frame(const run_plan& plan, mailboxes& boxes, int frame, std::string why) {
    const int group = plan.part.group_for_frame(frame);
    for (int r = 0; r < plan.part.group_size(); ++r) {
        data_msg msg;
        msg.frame = frame;
        msg.skipped = true;
        co_await boxes.data[static_cast<std::size_t>(plan.part.node_of(group, r))]->send(std::move(msg));
    }
    host_msg note;
    note.kind = host_msg::skipped;
    note.frame = frame;
    note.message = std::move(why);
    co_await boxes.host->send(std::move(note));
}

// Cuts one frame's step into its group's parts and sends them. Returns when the last node of the group
// has its part admitted to its mailbox (the frame's "distributed" moment).
asio::awaitable<void> distribute(const run_plan& plan, mailboxes& boxes, io::read_ahead& ra, int frame,
                                 io::step_data data, std::vector<std::byte> decoded) {
    const series& in = *plan.input;
    const int group = plan.part.group_for_frame(frame);
    const int gs = plan.part.group_size();
    auto node_of = [&](int r) { return static_cast<std::size_t>(plan.part.node_of(group, r)); };

    if (plan.dist == distribution::direct) {
        for (int r = 0; r < gs; ++r) {
            data_msg msg;
            msg.frame = frame;
            msg.box = in.bricked->bricks[static_cast<std::size_t>(r)].box;
            msg.buffer = std::move(data.pieces[static_cast<std::size_t>(r)]);
            msg.piece = r;
            co_await boxes.data[node_of(r)]->send(std::move(msg));
        }
        co_return;
    }

    std::span<const std::byte> voxels = decoded.empty() ? std::span<const std::byte>(data.pieces[0].span())
                                                        : std::span<const std::byte>(decoded);

    if (plan.dist == distribution::bricks) {
        for (int r = 0; r < gs; ++r) {
            data_msg msg;
            msg.frame = frame;
            msg.box = plan.decomp.data_box(r);
            msg.bytes = extract_box(voxels, in.dims, in.type, msg.box);
            co_await boxes.data[node_of(r)]->send(std::move(msg));
        }
    } else {  // slices: every z-slice to every node of the group, as the paper's broadcast did
        const std::size_t slice_bytes = static_cast<std::size_t>(in.dims.x * in.dims.y) * scalar_size(in.type);
        for (std::int64_t z = 0; z < in.dims.z; ++z) {
            const auto slice = voxels.subspan(static_cast<std::size_t>(z) * slice_bytes, slice_bytes);
            for (int r = 0; r < gs; ++r) {
                data_msg msg;
                msg.frame = frame;
                msg.box = box3{{0, 0, z}, {in.dims.x, in.dims.y, z + 1}};
                msg.bytes.assign(slice.begin(), slice.end());
                co_await boxes.data[node_of(r)]->send(std::move(msg));
            }
        }
    }
    for (auto& b : data.pieces) ra.give_back(std::move(b));
}

}  // namespace

std::vector<io::step_spec> read_plan(const run_plan& plan) {
    std::vector<io::step_spec> specs;
    for (int i = 0; i < plan.frames(); ++i) specs.push_back(spec_of(plan, i));
    return specs;
}

asio::awaitable<void> host_main(runtime::machine& m, const run_context& run, mailboxes& boxes, io::read_ahead& ra,
                                host_totals& out) {
    const run_plan& plan = run.plan;
    asio::thread_pool writer(1);
    std::map<int, metrics::frame_record> started;  // frames read but not yet appeared
    int in_flight = 0;
    // The collector refers to the locals above; the scope makes this coroutine wait for it.
    runtime::local_scope scope(co_await asio::this_coro::executor);
    scope.spawn(m, runtime::host_id, collector(run, boxes, out, ra, writer, started, in_flight));

    std::exception_ptr failure;
    try {
        const int n = plan.frames();
        for (int frame = 0; frame < n; ++frame) {
            if (m.stop_requested()) throw runtime::stopped{};
            io::step_data data;
            std::vector<std::byte> decoded;
            std::string unreadable;
            try {
                data = co_await ra.next();
                decoded = decode_if_needed(plan, frame, data);
            } catch (const tvvr::error& e) {
                if (!plan.skip_unreadable_steps) throw;
                unreadable = e.what();
                for (auto& b : data.pieces) ra.give_back(std::move(b));
            }
            if (!unreadable.empty()) {
                ++in_flight;
                co_await skip_frame(plan, boxes, frame, std::move(unreadable));
                continue;
            }
            metrics::frame_record rec;
            rec.step = plan.step_of(frame);
            rec.group = plan.part.group_for_frame(frame);
            rec.read_start = run.since_start(data.read_start);
            rec.read_end = run.since_start(data.read_end);
            rec.time = plan.input->time_of(rec.step).value_or(std::numeric_limits<double>::quiet_NaN());
            if (plan.dist != distribution::direct)
                rec.clipped = static_cast<double>(
                    count_clipped(decoded.empty() ? std::span<const std::byte>(data.pieces[0].span()) : std::span<const std::byte>(decoded),
                                  plan.input->type, plan.range.range));
            started[frame] = rec;
            // In flight: this frame, those read ahead of it, and those not yet appeared.
            ++in_flight;
            out.max_in_flight = std::max(out.max_in_flight, in_flight + (ra.steps_read() - (frame + 1)));
            co_await distribute(plan, boxes, ra, frame, std::move(data), std::move(decoded));
        }
    } catch (...) {
        failure = std::current_exception();
    }
    if (failure) m.stop_with(runtime::host_id, failure);  // `stopped` only confirms the stop
    co_await scope.join();
    if (failure) ra.cancel();
    co_await ra.idle();  // no read may be in flight when the I/O manager goes
    writer.join();
}

}  // namespace tvvr::pipeline
