// serve_views(): the host of an on-demand run. It waits for view requests, reads the steps they
// show (keeping the visited ones, reading ahead in the direction of play), cuts them into the
// group's bricks and collects the frames; the nodes are the pipeline's own (node_main).
#include "pipeline/on_demand.hpp"

#include <algorithm>
#include <cstring>
#include <deque>
#include <limits>
#include <map>
#include <thread>

#include <asio/post.hpp>
#include <asio/this_coro.hpp>

#include "common/memory.hpp"
#include "io/io_manager.hpp"
#include "pipeline/flow.hpp"
#include "runtime/event.hpp"
#include "runtime/local_scope.hpp"
#include "volume/bricked.hpp"

namespace tvvr::pipeline {

std::uint64_t view_queue::submit(view_request r) {
    pending p;
    p.latest = std::move(r);
    std::uint64_t dropped = 0;
    const bool was_empty = slot_.put(std::move(p), [&dropped](pending& waiting, pending&& next) {
        if (waiting.latest.answer) waiting.superseded.push_back(waiting.latest.ticket);
        else dropped = waiting.latest.ticket;
        waiting.latest = std::move(next.latest);  // latest-wins
    });
    if (was_empty) wake_host();
    return dropped;
}

void view_queue::close() {
    closed_.store(true, std::memory_order_seq_cst);
    wake_host();
}

void view_queue::attach(asio::io_context* ctx, std::function<void()> wake) {
    wake_ = std::move(wake);
    ctx_.store(ctx, std::memory_order_seq_cst);
}

void view_queue::detach() {
    ctx_.store(nullptr, std::memory_order_seq_cst);
    while (posting_.load(std::memory_order_seq_cst) != 0) std::this_thread::yield();
}

void view_queue::wake_host() {
    posting_.fetch_add(1, std::memory_order_seq_cst);
    if (asio::io_context* c = ctx_.load(std::memory_order_seq_cst)) asio::post(*c, [this] { wake_(); });
    posting_.fetch_sub(1, std::memory_order_seq_cst);
}

namespace {

bool same_range(const value_range& a, const value_range& b) { return a.lo == b.lo && a.hi == b.hi; }
bool same_range(const std::optional<value_range>& a, const std::optional<value_range>& b) {
    return a.has_value() == b.has_value() && (!a || same_range(*a, *b));
}

render::transfer_function load_view_tf(const run_plan& plan, const render::tf_request& base, const view_request& r) {
    render::tf_request rq = base;
    rq.preset_or_path = r.tf;
    if (r.tf != base.preset_or_path) rq.name.clear();  // --tf-name names a map of the --tf file only
    rq.opacity_scale = r.opacity_scale;
    return render::load_transfer_function(rq, r.range ? *r.range : plan.range.range);
}

std::shared_ptr<const frame_view> make_request_view(const run_plan& plan, const view_request& r, int frame,
                                                    render::transfer_function tf, const frame_view* previous) {
    auto v = std::make_shared<frame_view>();
    v->frame = frame;
    v->point.number = 0;  // what tvvr render --steps S:S renders the step as
    v->point.step0 = v->point.step1 = r.step;
    v->point.time = plan.input->time_of(r.step).value_or(r.step);
    v->params = r.camera;
    v->params.orbit_deg_per_frame = 0;
    if (!v->params.focus) v->params.focus = plan.params_for(v->point).focus;  // the volume's centre, as render fills it
    v->camera = camera_of(*plan.input, v->params, v->point);  // each step where its geometry puts it
    v->tf = std::move(tf);
    v->range = r.range ? *r.range : plan.range_of(v->point);
    v->preint = preint_of(plan, v->tf, previous);
    return v;
}

// A step in memory: its voxels in native byte order.
struct cached_step {
    int step = -1;
    io::aligned_buffer read;         // what was read
    std::vector<std::byte> decoded;  // when the read bytes are not the voxels themselves
    std::span<const std::byte> voxels() const {
        return decoded.empty() ? read.span() : std::span<const std::byte>(decoded);
    }
};

struct view_host {
    runtime::machine& m;
    const run_context& run;
    const run_plan& plan;
    const render::tf_request& tf_base;
    mailboxes& boxes;
    io::io_manager& io;
    view_queue& q;
    const view_result_fn& on_view;
    const view_error_fn& on_unreadable;
    views_result& out;
    runtime::event ev;

    std::deque<cached_step> cache;  // most recently used last
    int in_flight = 0;
    struct assembling {
        tvvr::image image;
        int pieces = 0;
        int needed = 0;
        std::uint64_t ticket = 0;
        bool answer = false;
        view_times times;
    };
    std::map<int, assembling> open;  // by frame
    int nodes_done = 0;

    view_host(runtime::machine& m_, const run_context& r, const render::tf_request& tb, mailboxes& b, io::io_manager& i,
              view_queue& q_, const view_result_fn& ov, const view_error_fn& ou, views_result& o)
        : m(m_),
          run(r),
          plan(r.plan),
          tf_base(tb),
          boxes(b),
          io(i),
          q(q_),
          on_view(ov),
          on_unreadable(ou),
          out(o),
          ev(m_.host_context().get_executor()) {}

    cached_step* find(int step) {
        for (auto it = cache.begin(); it != cache.end(); ++it)
            if (it->step == step) {
                cached_step c = std::move(*it);
                cache.erase(it);
                cache.push_back(std::move(c));
                return &cache.back();
            }
        return nullptr;
    }

    // The voxels of `step`, read when they are not in memory. Keeps plan.io.pool_steps steps.
    asio::awaitable<cached_step*> load(int step) {
        if (cached_step* c = find(step)) co_return c;
        const step_file& f = plan.input->steps[static_cast<std::size_t>(step)];
        cached_step c;
        c.step = step;
        c.read = allocating("a step read for a view", f.length, [&] { return io::aligned_buffer(f.length); });
        co_await io.read(f.data, f.offset, c.read.span());
        c.decoded = decode_read(*plan.input, step, c.read.span());
        if (!c.decoded.empty()) c.read = io::aligned_buffer();
        ++out.steps_read;
        while (!cache.empty() && static_cast<int>(cache.size()) >= std::max(1, plan.io.pool_steps)) cache.pop_front();
        cache.push_back(std::move(c));
        co_return &cache.back();
    }
};

// Everything the nodes send the host: frame pieces (assembled, then handed to on_view), and each
// node's totals at the end. Never waits on anything but its inbox.
asio::awaitable<void> view_collector(view_host& h) {
    const int P = h.plan.flow.part.processors();
    while (h.nodes_done < P) {
        host_msg received = co_await h.boxes.host->receive();
        if (std::holds_alternative<node_done>(received)) {
            ++h.nodes_done;
            continue;
        }
        if (std::holds_alternative<buffer_back>(received) || std::holds_alternative<skip_note>(received)) continue;
        frame_span& msg = std::get<frame_span>(received);
        auto it = h.open.find(msg.frame);
        if (it == h.open.end()) throw std::logic_error("a piece of view frame " + std::to_string(msg.frame) + " that is not open");
        auto& a = it->second;
        std::memcpy(a.image.rgba.data() + msg.span.begin * 4, msg.pixels.data(), msg.pixels.size() * sizeof(float));
        if (++a.pieces < a.needed) continue;
        tvvr::image img = std::move(a.image);
        const std::uint64_t ticket = a.ticket;
        const bool answer = a.answer;
        view_times times = a.times;
        times.assembled = std::chrono::steady_clock::now();
        h.open.erase(it);
        --h.in_flight;
        ++h.out.views;
        h.on_view(ticket, answer, std::move(img), times);
        h.ev.notify_all();
    }
}

asio::awaitable<void> view_host_main(view_host& h) {
    const run_plan& plan = h.plan;
    runtime::local_scope scope(co_await asio::this_coro::executor);
    scope.spawn(h.m, runtime::host_id, view_collector(h));
    std::exception_ptr failure;
    try {
        const int P = plan.flow.part.processors();
        const int L = plan.flow.part.groups();
        const runtime::partition part(P, L);
        const decomposition& decomp = plan.decomp_for(part.group_size());
        const series& in = *plan.input;
        int frame = 0;
        // The step each group's nodes hold their parts of (flow.hpp's frame_msg: every frame
        // keeps only the step it shows, keep_from = keep_to); a node renders its brick again when
        // the step and range are those of its previous frame.
        std::vector<int> held(static_cast<std::size_t>(L), -1);
        std::shared_ptr<const frame_view> last_view;
        std::optional<view_request> last_tf_of;
        render::transfer_function last_tf;
        int previous_step = -1, direction = 0;
        for (;;) {
            std::optional<view_queue::pending> p;
            // Wait for a free group and a request; while none waits, read ahead in the direction
            // of play (one step at a time, so a request waits at most for one read).
            for (;;) {
                if (h.m.stop_requested()) throw runtime::stopped{};
                if (h.q.closed()) break;
                if (h.in_flight < L && (p = h.q.take())) break;
                if (direction != 0 && h.in_flight < L) {
                    bool read_one = false;
                    for (int k = 1; k <= plan.io.readahead && k < plan.io.pool_steps; ++k) {
                        const int s = previous_step + direction * k;
                        if (s < 0 || s >= in.size()) break;
                        if (std::any_of(h.cache.begin(), h.cache.end(), [&](const cached_step& c) { return c.step == s; })) continue;
                        // A step that cannot be read is not read ahead again: a view of it says why.
                        bool failed = false;
                        try {
                            (void)co_await h.load(s);
                        } catch (const tvvr::error&) {
                            failed = true;
                        }
                        if (failed) direction = 0;
                        read_one = true;
                        break;
                    }
                    if (h.find(previous_step) == nullptr) direction = 0;  // fell out of memory: nothing to follow
                    if (read_one) continue;
                }
                co_await h.ev.wait();
            }
            if (!p) break;  // closed
            for (const std::uint64_t t : p->superseded) {
                ++h.out.superseded;
                h.on_view(t, true, tvvr::image(), view_times{});
            }
            const view_request& r = p->latest;
            const auto taken = std::chrono::steady_clock::now();
            if (previous_step >= 0 && r.step != previous_step) direction = r.step > previous_step ? 1 : -1;
            previous_step = r.step;
            const bool same_tf = last_tf_of && last_tf_of->tf == r.tf && same_range(last_tf_of->range, r.range) &&
                                 last_tf_of->opacity_scale == r.opacity_scale;
            if (!same_tf) {
                last_tf = load_view_tf(plan, h.tf_base, r);
                last_tf_of = r;
            }
            auto view = make_request_view(plan, r, frame, last_tf, last_view.get());
            last_view = view;
            const int group = part.group_for_frame(frame);
            int& k = held[static_cast<std::size_t>(group)];
            const bool keeps = k == r.step;
            // The step's voxels, read when they are not in memory. A step that cannot be read or
            // decoded fails its own view (on_unreadable), not the run, when the caller says so.
            const cached_step* c = nullptr;
            std::string unreadable;
            if (!keeps) {
                try {
                    c = co_await h.load(r.step);
                } catch (const tvvr::error& e) {
                    if (!h.on_unreadable) throw;
                    unreadable = e.what();
                }
            }
            if (!unreadable.empty()) {
                h.on_unreadable(r.ticket, unreadable);
                continue;  // nothing was sent: the frame position stays free
            }
            auto& a = h.open[frame];
            a.ticket = r.ticket;
            a.answer = r.answer;
            a.times.taken = taken;
            a.needed = part.group_size();
            a.image = allocating("a view being assembled",
                                 static_cast<std::uint64_t>(r.camera.width) * static_cast<std::uint64_t>(r.camera.height) * 16,
                                 [&] { return tvvr::image(r.camera.width, r.camera.height); });
            ++h.in_flight;
            for (int rank = 0; rank < part.group_size(); ++rank) {
                std::vector<step_part> parts;
                if (!keeps) {
                    const box3 box = decomp.data_box(rank);
                    const std::size_t bytes = static_cast<std::size_t>(box.count()) * scalar_size(in.type);
                    io::aligned_buffer cut(bytes);
                    extract_box_into(cut.span(), c->voxels(), in.dims, in.type, box);
                    parts.push_back(step_part{r.step, box, std::move(cut), false, nullptr});
                }
                // The last part cut (the rest is the nodes'); before its send, after which the
                // frame may be assembled and gone at any suspension.
                if (rank == part.group_size() - 1) a.times.sent = std::chrono::steady_clock::now();
                co_await h.boxes.data[static_cast<std::size_t>(part.node_of(group, rank))]->send(
                    data_msg{frame_msg{frame, L, view, r.step, std::move(parts), r.step}});
            }
            k = r.step;
            ++frame;
        }
        // The frames in flight finish, then the nodes end.
        while (h.in_flight > 0 && !h.m.stop_requested()) co_await h.ev.wait();
        for (auto& box : h.boxes.data) co_await box->send(data_msg{frames_over{}});
    } catch (...) {
        failure = std::current_exception();
    }
    if (failure) h.m.stop_with(runtime::host_id, failure);
    co_await scope.join();
    // A failed run still returns only once the queue is closed: until then the server may submit.
    while (!h.q.closed()) co_await h.ev.wait();
}

}  // namespace

std::shared_ptr<const frame_view> view_of(const run_plan& plan, const render::tf_request& tf_base, const view_request& r,
                                          int frame, const frame_view* previous) {
    return make_request_view(plan, r, frame, load_view_tf(plan, tf_base, r), previous);
}

views_result serve_views(const run_plan& plan, const render::tf_request& tf_base, view_queue& q, const view_result_fn& on_view,
                         const view_error_fn& on_unreadable, const std::function<void()>& on_error) {
    if (plan.flow.dist != distribution::bricks) throw std::logic_error("serve_views: bricks only (checked by the caller)");
    const int P = plan.flow.part.processors();
    views_result res;
    runtime::machine m({.nodes = P, .pin = plan.flow.pin});
    mailboxes boxes = mailboxes::for_plan(plan);
    io::io_manager io(m.host_context(), plan.io);
    const run_hooks hooks;
    const progress_fn no_progress;
    const regroup_fn no_regroup;
    const appear_fn no_appear;
    const run_context run{plan, hooks, no_progress, no_regroup, no_appear, std::chrono::steady_clock::now()};
    view_host h(m, run, tf_base, boxes, io, q, on_view, on_unreadable, res);
    m.on_stop([&] {
        boxes.close_all();
        asio::post(m.host_context(), [&] {
            io.cancel();
            h.ev.notify_all();
            if (on_error) on_error();
        });
    });
    q.attach(&m.host_context(), [&h] { h.ev.notify_all(); });
    // Before the host's context goes with the machine, however this returns.
    struct detach_on_exit {
        view_queue& q;
        ~detach_on_exit() { q.detach(); }
    } const detach{q};
    try {
        m.run([&]() -> asio::awaitable<void> { co_await view_host_main(h); },
              [&](int node) -> asio::awaitable<void> { co_await node_main(m, run, boxes, node); });
    } catch (const runtime::run_error&) {
        res.error = std::current_exception();
    }
    return res;
}

}  // namespace tvvr::pipeline
