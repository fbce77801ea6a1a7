// Threads, pinning, and the stop protocol of the emulated machine.
#include "runtime/machine.hpp"

#include <cerrno>
#include <cstdio>
#include <condition_variable>
#include <new>
#include <system_error>

#include <asio/co_spawn.hpp>
#include <asio/executor_work_guard.hpp>

#include "common/out_of_memory.hpp"
#include "runtime/mailbox.hpp"

namespace tvvr::runtime {

namespace {
std::string describe(const std::exception_ptr& e) {
    try {
        std::rethrow_exception(e);
    } catch (const std::bad_alloc&) {
        // The large allocations name themselves (common/memory.hpp); this is a small one.
        return "not enough memory: an allocation failed";
    } catch (const std::system_error& x) {
        // A thread that cannot be made (its stack under ulimit -v, the process's thread limit).
        if (x.code() == std::errc::resource_unavailable_try_again || x.code().value() == EAGAIN)
            return std::string("not enough memory (or threads) to start a thread: ") + x.what();
        return x.what();
    } catch (const std::exception& x) {
        return x.what();
    } catch (...) {
        return "unknown exception";
    }
}
std::string who(int node) { return node == host_id ? "host" : "node " + std::to_string(node); }
}  // namespace

run_error::run_error(int node, std::exception_ptr original, const std::string& message)
    : tvvr::error(who(node) + ": " + message), node_(node), original_(std::move(original)), message_(message) {}

machine::machine(machine_options opts) {
    if (opts.nodes < 1) throw tvvr::error("a machine needs at least 1 node, not " + std::to_string(opts.nodes));
    const std::vector<int> cores = usable_cores();
    const int n = opts.nodes;
    const int ncores = static_cast<int>(cores.size());
    core_of_.assign(static_cast<std::size_t>(n), -1);
    const bool fits = n <= ncores;
    if (opts.pin == pin_mode::on || (opts.pin == pin_mode::automatic && fits)) {
        for (int i = 0; i < n && ncores > 0; ++i)
            core_of_[static_cast<std::size_t>(i)] = cores[static_cast<std::size_t>(i % ncores)];
        distinct_cores_ = fits;
    }
    if (!fits && opts.pin != pin_mode::off)
        note_ = std::to_string(n) + " nodes on " + std::to_string(ncores) + " cores: nodes share cores" +
                (opts.pin == pin_mode::on ? " (pinned round-robin)" : " (not pinned)");
    for (int i = 0; i < n; ++i) nodes_.push_back(std::make_unique<thread_state>());
    host_ = std::make_unique<thread_state>();
}

machine::~machine() {
    // run() joins its threads before returning; a machine that never ran has none.
    for (auto& t : nodes_)
        if (t->thread.joinable()) t->thread.join();
    if (host_->thread.joinable()) host_->thread.join();
}

void machine::on_stop(std::function<void()> hook) {
    std::lock_guard lock(mutex_);
    hooks_.push_back(std::move(hook));
}

void machine::stop_all() {
    if (stopping_.exchange(true, std::memory_order_acq_rel)) return;
    // A run that stops may be out of memory (the common cause under ulimit -v): the reserve
    // goes back first, so that closing the mailboxes and waking their coroutines finds memory.
    release_memory_reserve();
    // The hooks are registered before run() and never change after: no copy (an allocation
    // that could fail right here) and no lock needed.
    for (auto& h : hooks_) {
        try {
            h();
        } catch (const std::bad_alloc&) {
            // A mailbox that could not wake its coroutines leaves them suspended for ever: the
            // run can neither finish nor stop, so it ends here, as one line.
            die_of_memory(TVVR_OOM_MESSAGE("while stopping the run"));
        }
    }
}

void machine::request_stop() { stop_all(); }

void machine::fail(int node, std::exception_ptr e) {
    bool is_stop = false;
    try {
        std::rethrow_exception(e);
    } catch (const stopped&) {
        is_stop = true;
    } catch (...) {
    }
    if (!is_stop) {
        std::lock_guard lock(mutex_);
        if (!first_error_) {
            first_error_ = e;
            first_error_node_ = node;
        }
    }
    stop_all();
}

void machine::task_done() {
    if (running_.fetch_sub(1, std::memory_order_acq_rel) == 1) {
        for (auto& t : nodes_) t->ctx.stop();
        host_->ctx.stop();
    }
}

void machine::start(asio::io_context& ctx, int id, asio::awaitable<void> stage) {
    asio::co_spawn(ctx, std::move(stage), [this, id](std::exception_ptr e) {
        // The task counts as done however fail() ends: a task never done keeps every loop
        // running, and the run would hang instead of ending.
        struct done {
            machine* m;
            ~done() { m->task_done(); }
        } guard{this};
        if (e) fail(id, e);
    });
}

void machine::spawn(int node, asio::awaitable<void> stage) {
    // The caller is a running task, so running_ > 0 and cannot reach 0 before this increment:
    // relaxed is enough for the increment itself; task_done's acq_rel orders the rest.
    running_.fetch_add(1, std::memory_order_relaxed);
    try {
        start(node == host_id ? host_->ctx : node_context(node), node, std::move(stage));
    } catch (...) {
        // Not started (co_spawn could not allocate its frame): the caller gets the exception,
        // and the count must not wait for a task that does not exist.
        task_done();
        throw;
    }
}

void machine::run(std::function<asio::awaitable<void>()> host_main,
                  std::function<asio::awaitable<void>(int node)> node_main) {
    if (ran_) throw tvvr::error("a machine runs once");
    ran_ = true;
    // Every thread is made first, parked: a thread that cannot be made (its stack under
    // ulimit -v, the process's thread limit) fails the run before any coroutine started, so the
    // threads already made simply return and nothing is left half running.
    std::mutex gate_mutex;
    std::condition_variable gate_cv;
    int gate = 0;  // 0: wait, 1: run, -1: give up
    auto loop = [this, &gate_mutex, &gate_cv, &gate](thread_state& t, int id, int core) {
        {
            std::unique_lock lock(gate_mutex);
            gate_cv.wait(lock, [&] { return gate != 0; });
            if (gate < 0) return;
        }
        char name[32];
        std::snprintf(name, sizeof name, id == host_id ? "host" : "node %d", id);
        name_this_thread_for_memory_errors(name);
        if (core >= 0) pin_this_thread(core);
        t.placed.requested_core = core;
        try {
            t.placed.affinity = this_thread_affinity();
        } catch (...) {
            // Out of memory before the first handler (a thread's entry is noexcept: this was
            // std::terminate): the run stops with the error, and this loop still runs below,
            // so its coroutines wind down.
            fail(id, std::current_exception());
        }
        // A coroutine suspended in a mailbox holds no work on the loop; the guard keeps the
        // loop alive until the last main coroutine ends and task_done() stops it.
        auto guard = asio::make_work_guard(t.ctx);
        // A bad_alloc that escapes a handler lost the coroutine that handler was to resume
        // (Asio's own completion paths): the run can neither finish nor stop, so it ends as one
        // line. Anything else escaping is a bug and terminates as before.
        try {
            t.ctx.run();
        } catch (const std::bad_alloc&) {
            die_of_memory(TVVR_OOM_MESSAGE("in an event loop's handler"));
        }
    };
    // Nothing runs until every thread exists and every main coroutine was spawned: a failure
    // in either (a thread's stack, a coroutine frame) lets the parked threads return, so that
    // none waits at the gate for ever and the error is one line.
    try {
        for (int i = 0; i < nodes(); ++i)
            nodes_[static_cast<std::size_t>(i)]->thread =
                std::thread(loop, std::ref(*nodes_[static_cast<std::size_t>(i)]), i, core_of_[static_cast<std::size_t>(i)]);
        host_->thread = std::thread(loop, std::ref(*host_), host_id, -1);
        running_.store(nodes() + 1, std::memory_order_release);
        // Spawn before the loops run so no loop can find itself without work and return.
        start(host_->ctx, host_id, host_main());
        for (int i = 0; i < nodes(); ++i) start(nodes_[static_cast<std::size_t>(i)]->ctx, i, node_main(i));
    } catch (...) {
        {
            const std::lock_guard lock(gate_mutex);
            gate = -1;
        }
        gate_cv.notify_all();
        for (auto& t : nodes_)
            if (t->thread.joinable()) t->thread.join();
        if (host_->thread.joinable()) host_->thread.join();
        try {
            throw;
        } catch (const std::bad_alloc&) {
            throw tvvr::error("not enough memory to start the threads and coroutines of " + std::to_string(nodes()) +
                              " nodes and the host");
        } catch (const std::system_error& e) {
            throw tvvr::error("not enough memory (or threads) to start the threads of " + std::to_string(nodes()) +
                              " nodes and the host: " + e.what());
        }
    }
    {
        const std::lock_guard lock(gate_mutex);
        gate = 1;
    }
    gate_cv.notify_all();

    for (auto& t : nodes_) t->thread.join();
    host_->thread.join();

    if (first_error_) throw run_error(first_error_node_, first_error_, describe(first_error_));
}

}  // namespace tvvr::runtime
