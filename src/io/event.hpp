// A one-thread condition: coroutines wait, notify_all wakes every waiter (a timer that is cancelled).
#pragma once

#include <asio/awaitable.hpp>
#include <asio/redirect_error.hpp>
#include <asio/steady_timer.hpp>
#include <asio/use_awaitable.hpp>

namespace tvvr::io {

// Only for coroutines of one io_context run by one thread. A notify_all with no waiter is lost,
// so waiters check their condition in a loop right before waiting (nothing can run between the
// check and the wait on one thread).
class event {
public:
    explicit event(const asio::any_io_executor& ex) : timer_(ex, asio::steady_timer::time_point::max()) {}
    asio::awaitable<void> wait() {
        std::error_code ec;
        co_await timer_.async_wait(asio::redirect_error(asio::use_awaitable, ec));
    }
    void notify_all() { timer_.cancel(); }

private:
    asio::steady_timer timer_;
};

}  // namespace tvvr::io
