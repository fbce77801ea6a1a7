// run_animation(): builds a plan's mailboxes and I/O, starts the machine with the host and node
// coroutines, and gathers what they measured.
#include "pipeline/animator.hpp"

#include <algorithm>
#include <signal.h>

#include <csignal>
#include <map>

#include <asio/signal_set.hpp>

#include "common/stop_signal.hpp"
#include "pipeline/flow.hpp"
#include "pipeline/frame_output.hpp"

namespace tvvr::pipeline {

void mailboxes::close_all() {
    for (auto& b : data) b->close();
    for (auto& b : peer) b->close();
    host->close();
}

mailboxes mailboxes::for_plan(const run_plan& plan) {
    mailboxes boxes;
    for (int i = 0; i < plan.flow.part.processors(); ++i) {
        boxes.data.push_back(std::make_unique<runtime::mailbox<data_msg>>(plan.flow.data_capacity));
        boxes.peer.push_back(std::make_unique<runtime::mailbox<peer_msg>>(plan.flow.peer_capacity));
    }
    boxes.host = std::make_unique<runtime::mailbox<host_msg>>(plan.flow.host_capacity);
    return boxes;
}

result animate(const run_plan& plan, const progress_fn& on_frame, const run_hooks& hooks, const regroup_fn& regroup) {
    result r = run_animation(plan, on_frame, hooks, regroup);
    if (r.error) std::rethrow_exception(r.error);
    return r;
}

result animate(const series& s, const options& o, const progress_fn& on_frame, const run_hooks& hooks) {
    return animate(make_plan(s, o), on_frame, hooks);
}

result run_animation(const run_plan& plan, const progress_fn& on_frame, const run_hooks& hooks, const regroup_fn& asked,
                     const appear_fn& on_appear, const partitions_fn& on_partitions) {
    const int P = plan.flow.part.processors();
    result res;
    res.range = plan.range;

    // Each frame's L: the plan's, the caller's `asked`, or -L auto's policy, which the host feeds
    // the frames that appeared since it last asked (in the order they appeared) before it asks
    // for the next frame's L. on_partitions hears every new L.
    std::optional<regroup_policy> policy;
    if (plan.flow.auto_partitions()) policy.emplace(plan, hooks.force_partitions);
    int reported = policy ? policy->first_L() : plan.flow.part.groups();
    if (on_partitions) on_partitions(reported);
    std::size_t fed = 0;  // of the host's appeared frames, those the policy has seen
    const regroup_fn regroup = !policy && !on_partitions ? asked : [&](int frame, int L, const std::vector<metrics::frame_record>& appeared) {
        int next = L;
        if (policy) {
            for (; fed < appeared.size(); ++fed) (void)policy->step(appeared[fed]);
            next = policy->L_of(frame);
        } else if (asked) {
            next = asked(frame, L, appeared);
        }
        if (next != reported && on_partitions) on_partitions(next);
        reported = next;
        return next;
    };
    runtime::machine m({.nodes = P, .pin = plan.flow.pin});
    mailboxes boxes = mailboxes::for_plan(plan);

    // The I/O manager and its read-ahead belong to the host's loop; they are built here, before
    // the host's thread starts, so a stop hook can reach them.
    io::io_manager io(m.host_context(), plan.io, hooks.fake_ring_errno);
    // The range scan's reads of the run's steps, when it kept them: not read again.
    std::map<int, io::step_data> preloaded;
    std::vector<io::aligned_buffer> scan_pool;  // the scan's other buffers, reused (no fresh pages)
    if (plan.io.kept) {
        scan_pool = std::move(plan.io.kept->pool);
        plan.io.kept->pool.clear();
        for (std::size_t i = 0; i < plan.read_steps.size(); ++i) {
            const auto it = plan.io.kept->by_step.find(plan.read_steps[i]);
            if (it == plan.io.kept->by_step.end()) continue;
            preloaded.emplace(static_cast<int>(i), std::move(it->second));
            plan.io.kept->by_step.erase(it);
        }
        plan.io.kept->by_step.clear();  // the rest freed
    }
    // Not preallocated: touching the whole pool (K + 2 steps) before the run delayed its start by
    // the zeroing of every fresh page, and a pool that rendering keeps drained never needs all of
    // it. Buffers come as reads need them (from the kept huge mappings, common/huge_pages.hpp).
    // Measured on the 16-step opaque job (Zen 5 VM, alternated, 6 runs each): 0.283 -> 0.261 s
    // median wall time, 118 -> 110 MB resident; the default map's job unchanged (0.177 / 0.173 s).
    io::read_ahead ra(io, read_plan(plan), {.depth = plan.io.readahead, .pool_steps = plan.io.pool_steps, .preallocate = false},
                      std::move(scan_pool), std::move(preloaded));
    m.on_stop([&] {
        boxes.close_all();
        asio::post(m.host_context(), [&ra] { ra.cancel(); });
    });

    // The handlers from before the run (app/signals.cpp) come back when it ends: asio resets a
    // signal to SIG_DFL when its last signal_set goes, and a signal while the report is written
    // must not end tvvr by the signal. Declared before `signals`, so it runs after asio's reset.
    struct restore_handlers {
        struct sigaction int_ {}, term_{}, hup_{};
        bool saved = false;
        restore_handlers(const restore_handlers&) = delete;
        restore_handlers& operator=(const restore_handlers&) = delete;
        explicit restore_handlers(bool save)
            : saved(save && sigaction(SIGINT, nullptr, &int_) == 0 && sigaction(SIGTERM, nullptr, &term_) == 0 &&
                    sigaction(SIGHUP, nullptr, &hup_) == 0) {}
        ~restore_handlers() {
            if (!saved) return;
            sigaction(SIGINT, &int_, nullptr);
            sigaction(SIGTERM, &term_, nullptr);
            sigaction(SIGHUP, &hup_, nullptr);
        }
    } const restore(plan.catch_signals);
    std::optional<asio::signal_set> signals;
    int caught = 0;
    if (plan.catch_signals) {
        signals.emplace(m.host_context(), SIGINT, SIGTERM);
        // SIGHUP (a closed terminal or ssh session) stops the run as SIGTERM does, unless it is
        // ignored (nohup).
        if (restore.saved && restore.hup_.sa_handler != SIG_IGN) signals->add(SIGHUP);
        // A signal that came after the plan was made and before this handler took over was only
        // noted (app::stop_at_safe_points): it stops the run as soon as the host's loop starts.
        asio::post(m.host_context(), [&] {
            // Taken (reset to 0): from here it is this run's stop, reported as one, and the
            // report's files are still written.
            if (const int sig = stop_signal.exchange(0); sig != 0 && caught == 0) {
                caught = sig;
                m.request_stop();
            }
        });
        signals->async_wait([&](const asio::error_code& ec, int sig) {
            if (ec) return;
            caught = sig;
            m.request_stop();
            // A second signal ends the process at once, as a user pressing Ctrl-C twice expects.
            std::signal(SIGINT, SIG_DFL);
            std::signal(SIGTERM, SIG_DFL);
            if (restore.hup_.sa_handler != SIG_IGN) std::signal(SIGHUP, SIG_DFL);
        });
    }

    // The font and the movie file are set up here: a missing font or an unwritable movie fails
    // before the first read.
    frame_output frames(plan);
    host_totals totals;
    // A scan of every step for the value range (make_plan) is part of the wait for the first
    // frame: the run's clock starts that much earlier, so the start-up latency includes it.
    const auto scan = std::chrono::duration_cast<std::chrono::steady_clock::duration>(
        std::chrono::duration<double>(plan.range.scan_seconds));
    const run_context run{plan, hooks, on_frame, regroup, on_appear, std::chrono::steady_clock::now() - scan};
    try {
        m.run([&]() -> asio::awaitable<void> { co_await host_main(m, run, boxes, ra, totals, frames); },
              [&](int node) -> asio::awaitable<void> { co_await node_main(m, run, boxes, node); });
    } catch (const runtime::run_error&) {
        res.error = std::current_exception();  // every thread is joined: totals are safe to read
    }

    // The movie of the frames that came in order (all of them, unless the run stopped early).
    try {
        frames.finish();
    } catch (const tvvr::error&) {
        if (!res.error) res.error = std::current_exception();
    }
    res.movie_frames = frames.movie_frames();
    // --resume --movie: the movie from the frame files, once every frame is there.
    if (plan.output.movie_from_files() && !res.error) {
        try {
            res.movie_frames = write_movie_from_frames(plan);
        } catch (const tvvr::error&) {
            res.error = std::current_exception();
        }
    }
    res.backend = io.backend();
    res.bytes_read = io.bytes_read();
    res.steps_read = ra.steps_read();
    res.placement_note = m.placement_note();
    res.pinned = m.distinct_cores();
    res.max_frames_in_flight = totals.max_in_flight;
    res.frames_in_flight_bound = plan.flow.frames_in_flight_bound;
    res.composite_bytes = totals.composite_bytes;
    res.signal = caught;
    res.t0 = run.t0;
    res.skipped = std::move(totals.skipped);
    // The frames that appeared after the last was distributed: measured too (the cache keeps
    // them), unless the run failed or was stopped, which the cache does not learn from.
    const bool stopped = res.error || caught != 0;
    if (policy && !stopped)
        for (; fed < totals.frames.size(); ++fed) (void)policy->step(totals.frames[fed]);
    res.log.frames = std::move(totals.frames);
    for (const auto& f : res.log.frames) {
        const camera_params c = plan.params_for(plan.line.frames[static_cast<std::size_t>(f.frame)]);
        res.log.cameras.push_back({f.frame, c.azimuth_deg, c.elevation_deg, c.distance, c.fov_deg, c.roll_deg, c.zoom,
                                   c.focus.value_or(std::array<double, 3>{0, 0, 0})});
    }
    std::sort(res.log.frames.begin(), res.log.frames.end(), [](const auto& a, const auto& b) { return a.frame < b.frame; });
    res.log.nodes = std::move(totals.nodes);
    std::sort(res.log.nodes.begin(), res.log.nodes.end(), [](const auto& a, const auto& b) { return a.node < b.node; });
    // The host's I/O is its reads; distribution (cutting bricks, copying slices) overlaps
    // them in time, so adding the two would count some moments twice.
    res.log.host_io_busy = io.busy_time().count();
    res.log.frames_written = plan.output.write_frames;
    if (policy) res.regroup = policy->finish(stopped);
    return res;
}

}  // namespace tvvr::pipeline
