// The one-thread primitives: event, local_scope, local_semaphore. Interleavings are forced by
// the primitives themselves on one io_context run by one thread, never by sleeps.
#include <boost/test/unit_test.hpp>

#include <algorithm>
#include <chrono>
#include <new>
#include <stdexcept>
#include <string>
#include <vector>

#include <asio/co_spawn.hpp>
#include <asio/detached.hpp>
#include <asio/io_context.hpp>
#include <asio/post.hpp>
#include <asio/this_coro.hpp>
#include <asio/use_awaitable.hpp>

#include "runtime/event.hpp"
#include "runtime/local_scope.hpp"
#include "runtime/local_semaphore.hpp"
#include "runtime/machine.hpp"
#include "support/forked_child.hpp"

using namespace tvvr::runtime;

namespace utf = boost::unit_test;

namespace {

// Runs `f` on a fresh io_context until nothing is left to run; returns whether f finished.
template <class F>
bool run_one_thread(F f) {
    asio::io_context ctx(1);
    bool finished = false;
    asio::co_spawn(
        ctx,
        [&]() -> asio::awaitable<void> {
            co_await f(ctx.get_executor());
            finished = true;
        },
        [](std::exception_ptr e) {
            if (e) std::rethrow_exception(e);
        });
    ctx.run();
    return finished;
}

}  // namespace

BOOST_AUTO_TEST_SUITE(one_thread_event)

BOOST_AUTO_TEST_CASE(notify_all_wakes_every_waiter_and_a_notify_with_no_waiter_is_lost, *utf::timeout(10)) {
    asio::io_context ctx(1);
    event ev(ctx.get_executor());
    bool go = false;
    int wakeups = 0, through = 0;
    ev.notify_all();  // nobody waits yet: lost
    for (int i = 0; i < 3; ++i)
        asio::co_spawn(
            ctx,
            [&]() -> asio::awaitable<void> {
                do {
                    co_await ev.wait();
                    ++wakeups;
                } while (!go);
                ++through;
            },
            asio::detached);
    // Each post below runs after every handler queued before it: the waiters have parked
    // (first), have woken and parked again (second), have gone through (third).
    int seen_parked = -1, seen_after_first = -1, through_after_first = -1;
    asio::post(ctx, [&] {
        seen_parked = wakeups;
        ev.notify_all();
        asio::post(ctx, [&] {
            seen_after_first = wakeups;
            through_after_first = through;
            go = true;
            ev.notify_all();
        });
    });
    ctx.run();  // returns only when no coroutine waits any more
    BOOST_TEST(seen_parked == 0);
    BOOST_TEST(seen_after_first == 3);
    BOOST_TEST(through_after_first == 0);
    BOOST_TEST(wakeups == 6);
    BOOST_TEST(through == 3);
}

BOOST_AUTO_TEST_SUITE_END()

BOOST_AUTO_TEST_SUITE(one_node_semaphore)

BOOST_AUTO_TEST_CASE(acquire_waits_for_a_release_and_admits_no_more_than_the_permits, *utf::timeout(10)) {
    asio::io_context ctx(1);
    local_semaphore sem(ctx.get_executor(), 2);
    int holding = 0, most = 0, done = 0;
    for (int i = 0; i < 7; ++i)
        asio::co_spawn(
            ctx,
            [&]() -> asio::awaitable<void> {
                co_await sem.acquire();
                most = std::max(most, ++holding);
                // Hold the permit across a trip through the queue, so others try meanwhile.
                co_await asio::post(ctx, asio::use_awaitable);
                co_await asio::post(ctx, asio::use_awaitable);
                --holding;
                ++done;
                sem.release();
            },
            asio::detached);
    ctx.run();
    BOOST_TEST(done == 7);
    BOOST_TEST(most == 2);
    BOOST_TEST(sem.available() == 2);
}

BOOST_AUTO_TEST_CASE(close_wakes_a_waiter_with_stopped_and_later_acquires_throw, *utf::timeout(10)) {
    asio::io_context ctx(1);
    local_semaphore sem(ctx.get_executor(), 0);
    int stopped_seen = 0;
    auto waiter = [&]() -> asio::awaitable<void> {
        try {
            co_await sem.acquire();
        } catch (const stopped&) {
            ++stopped_seen;
        }
    };
    asio::co_spawn(ctx, waiter(), asio::detached);
    asio::post(ctx, [&] {
        BOOST_TEST(stopped_seen == 0);  // still waiting: no permit
        sem.close();
    });
    ctx.run();
    BOOST_TEST(stopped_seen == 1);
    ctx.restart();
    asio::co_spawn(ctx, waiter(), asio::detached);
    ctx.run();
    BOOST_TEST(stopped_seen == 2);
}

BOOST_AUTO_TEST_SUITE_END()

BOOST_AUTO_TEST_SUITE(one_node_scope)

// A stage of the scope test: parks until `released`, counts its end however it ends. (A free
// coroutine: a lambda coroutine's captures would die with the lambda before the stage runs.)
asio::awaitable<void> parked_stage(event& go, const bool& released, int& ended, bool fail) {
    struct count {
        int& n;
        ~count() { ++n; }
    } c{ended};
    while (!released) co_await go.wait();
    if (fail) throw std::runtime_error("stage 2 failed");
}

// On a machine's node, as the pipeline uses it: join() returns only after every stage ended,
// also those that ended by an exception, and the first such exception stops the run.
BOOST_AUTO_TEST_CASE(join_waits_for_every_stage_also_those_that_throw, *utf::timeout(30)) {
    machine m({.nodes = 1});
    // Written on the node's thread, read after run() joined it.
    int ended = 0, live_parked = -1, live_at_join = -1, ended_at_join = -1;
    try {
        m.run([]() -> asio::awaitable<void> { co_return; },
              [&](int node) -> asio::awaitable<void> {
                  const auto ex = co_await asio::this_coro::executor;
                  local_scope scope(ex);
                  event go(ex);
                  bool released = false;
                  for (int i = 0; i < 4; ++i) scope.spawn(m, node, parked_stage(go, released, ended, i == 2));
                  co_await asio::post(ex, asio::use_awaitable);
                  live_parked = scope.live();
                  released = true;
                  go.notify_all();
                  co_await scope.join();
                  live_at_join = scope.live();
                  ended_at_join = ended;
              });
        BOOST_FAIL("the failed stage did not reach run()");
    } catch (const run_error& e) {
        BOOST_TEST(e.node() == 0);
        BOOST_TEST(e.message() == "stage 2 failed");
    }
    BOOST_TEST(live_parked == 4);
    BOOST_TEST(live_at_join == 0);
    BOOST_TEST(ended_at_join == 4);
}

BOOST_AUTO_TEST_CASE(join_with_no_stage_returns_at_once, *utf::timeout(10)) {
    const bool finished = run_one_thread([](asio::any_io_executor ex) -> asio::awaitable<void> {
        local_scope scope(ex);
        co_await scope.join();
        BOOST_TEST(scope.live() == 0);
    });
    BOOST_TEST(finished);
}

// The owner of a scope that leaves while a stage still runs (its join() could not start: no
// memory for the coroutine frame) would free the state the stage refers to under it: node_main's
// node_state, host_main's collector map, freed and then written (heap corruption, SIGSEGV in CI).
// The scope ends the process instead, as the last net does: one line naming the memory, exit 1.
// In a child process, since that is the end of it; the stage parks for ever, so without the net
// the child would hang (the parent gives it 20 s).
BOOST_AUTO_TEST_CASE(a_scope_left_while_a_stage_runs_ends_the_process_with_one_line, *utf::timeout(60)) {
    const auto r = tvvr::test::in_forked_child(
        [] {
            machine m({.nodes = 1});
            bool released = false;
            int ended = 0;
            try {
                m.run([]() -> asio::awaitable<void> { co_return; },
                      [&](int node) -> asio::awaitable<void> {
                          const auto ex = co_await asio::this_coro::executor;
                          event go(ex);
                          local_scope scope(ex);
                          scope.spawn(m, node, parked_stage(go, released, ended, false));
                          co_await asio::post(ex, asio::use_awaitable);  // the stage is parked on `go`
                          throw std::bad_alloc();  // as `co_await scope.join()` throws when its frame cannot be had
                      });
            } catch (...) {
            }
            return 3;  // run() returned: the stage was left running
        },
        std::chrono::seconds(20));
    BOOST_TEST_CONTEXT("child: " << (r.hung ? "hung" : "ended") << ", status " << r.status << ", signal " << r.signal
                                 << ", stderr: " << r.err) {
        BOOST_TEST_REQUIRE(!r.hung);
        BOOST_TEST(r.status == 1);
        BOOST_TEST(r.err == "tvvr: node 0: not enough memory: a small allocation failed while waiting for a node's stages "
                            "to end; lower -P, --image or --readahead, or allow more memory\n");
    }
}

BOOST_AUTO_TEST_SUITE_END()
