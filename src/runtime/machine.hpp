// The emulated distributed-memory machine: P nodes and a host, each one thread with its own
// event loop, pinned to its own core where the machine has enough of them.
#pragma once

#include <asio/awaitable.hpp>
#include <asio/io_context.hpp>
#include <atomic>
#include <exception>
#include <functional>
#include <memory>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

#include "common/error.hpp"
#include "runtime/pinning.hpp"

namespace tvvr::runtime {

// The id of the host in errors and records; nodes are 0..P-1.
inline constexpr int host_id = -1;

// The first error of a run, with the node that raised it. what() reads
// "node 3: <original message>" ("host: ..." for the host); original() is the exception
// the node threw, for callers that want its type.
class run_error : public tvvr::error {
public:
    run_error(int node, std::exception_ptr original, const std::string& message);
    int node() const { return node_; }
    const std::exception_ptr& original() const { return original_; }
    // The original message without the "node N: " prefix.
    const std::string& message() const { return message_; }

private:
    int node_;
    std::exception_ptr original_;
    std::string message_;
};

struct machine_options {
    int nodes = 1;
    pin_mode pin = pin_mode::automatic;
};

// What the kernel granted one node's thread, read by that thread after pinning.
struct node_placement {
    int requested_core = -1;    // -1: not pinned
    std::vector<int> affinity;  // sched_getaffinity of the node's thread
};

// Owns the threads and event loops. A machine runs once: run() starts the threads, spawns the
// host's and every node's main coroutine, and returns when all of them have finished.
//
// Stopping: the first exception thrown by any main coroutine (other than `stopped`) is kept,
// stop hooks run (they close mailboxes, which wakes every waiting coroutine with `stopped`),
// and run() rethrows it as run_error once every coroutine has ended and every thread is
// joined. request_stop() does the same without an error, for signals.
class machine {
public:
    explicit machine(machine_options opts);
    ~machine();
    machine(const machine&) = delete;
    machine& operator=(const machine&) = delete;

    int nodes() const { return static_cast<int>(nodes_.size()); }
    asio::io_context& node_context(int node) { return nodes_.at(static_cast<std::size_t>(node))->ctx; }
    asio::io_context& host_context() { return host_->ctx; }

    // True when the nodes were pinned to distinct cores; false when there are more nodes than
    // cores (pin auto leaves them unpinned; pin on pins them round-robin) or pinning is off.
    bool distinct_cores() const { return distinct_cores_; }
    // One sentence for the user when nodes share cores, empty otherwise.
    const std::string& placement_note() const { return note_; }
    // Valid after run(): what each node's thread was granted.
    const node_placement& placement(int node) const { return nodes_.at(static_cast<std::size_t>(node))->placed; }

    // Registers a function called once, from any thread, when the run stops early (error or
    // request_stop). Register before run().
    void on_stop(std::function<void()> hook);

    // Any thread: stop the run with this error from `node` (host_id for the host), as if that
    // node's main coroutine had thrown it, while the caller goes on to wind down its own stages.
    void stop_with(int node, std::exception_ptr error) { fail(node, std::move(error)); }

    // Any thread: stop the run as if an error happened, but report none.
    void request_stop();
    bool stop_requested() const { return stopping_.load(std::memory_order_acquire); }
    // The flag behind stop_requested(), for a long computation that polls it without a
    // suspension point (the ray caster, once per image row). Set once, never cleared.
    const std::atomic<bool>& stop_flag() const { return stopping_; }

    // Starts `stage` on `node` (host_id for the host) without waiting for it. Call only from a
    // coroutine of this machine while it runs. The stage counts as running: run() returns only
    // after it ends, and an exception it throws stops the run like one from a main coroutine.
    void spawn(int node, asio::awaitable<void> stage);

    // Runs host_main on the host and node_main(i) on node i, all concurrently. Blocks the
    // calling thread (which is none of the machine's) until all have finished.
    void run(std::function<asio::awaitable<void>()> host_main,
             std::function<asio::awaitable<void>(int node)> node_main);

private:
    struct thread_state {
        asio::io_context ctx{1};
        std::thread thread;
        node_placement placed;
    };
    void fail(int node, std::exception_ptr e);
    void stop_all();
    void task_done();
    void start(asio::io_context& ctx, int id, asio::awaitable<void> stage);

    std::vector<std::unique_ptr<thread_state>> nodes_;
    std::unique_ptr<thread_state> host_;
    std::vector<int> core_of_;  // per node, -1 = unpinned
    bool distinct_cores_ = false;
    std::string note_;

    std::mutex mutex_;  // guards first_error_, hooks_
    std::exception_ptr first_error_;
    int first_error_node_ = 0;
    std::vector<std::function<void()>> hooks_;
    // acq_rel on the flag orders the hooks' effects before any reader that sees it set.
    std::atomic<bool> stopping_{false};
    // Counts main coroutines still running; the last to finish (acq_rel: it sees every other
    // task's writes) releases the event loops.
    std::atomic<int> running_{0};
    bool ran_ = false;
};

}  // namespace tvvr::runtime
