// A one-thread condition: coroutines of one node wait on it, notify_all wakes every waiter.
#pragma once

#include <asio/any_io_executor.hpp>
#include <asio/awaitable.hpp>
#include <asio/redirect_error.hpp>
#include <asio/steady_timer.hpp>
#include <asio/use_awaitable.hpp>

namespace tvvr::runtime {

// The one wake-up primitive of the runtime, the I/O manager and the read-ahead: a timer that
// never expires, which wait() awaits and notify_all() cancels.
//
// Only for coroutines of one io_context run by one thread (a node's, or the host's): no
// atomics, no mutex. A notify_all with no waiter is lost, so a waiter checks its condition in
// a loop right before waiting; nothing can run between the check and the wait on one thread:
//     while (!ready) co_await ev.wait();
class event {
public:
    explicit event(const asio::any_io_executor& ex) : timer_(ex, asio::steady_timer::time_point::max()) {}
    event(const event&) = delete;
    event& operator=(const event&) = delete;

    // Suspends until the next notify_all (at the earliest; callers re-check their condition).
    asio::awaitable<void> wait() {
        asio::error_code ignored;  // operation_aborted: notified
        co_await timer_.async_wait(asio::redirect_error(asio::use_awaitable, ignored));
    }
    // Resumes every coroutine waiting now, each through the context's queue (never inline).
    void notify_all() { timer_.cancel(); }

private:
    asio::steady_timer timer_;
};

}  // namespace tvvr::runtime
