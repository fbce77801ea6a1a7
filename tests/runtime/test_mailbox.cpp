// Mailboxes between nodes: moves not copies, bounded occupancy, FIFO per sender, clean shutdown.
#include <boost/test/unit_test.hpp>
#include <stdexcept>

#include <asio/co_spawn.hpp>
#include <asio/detached.hpp>
#include <asio/io_context.hpp>

#include "counted.hpp"
#include "support/failing_new.hpp"
#include "runtime/machine.hpp"
#include "runtime/mailbox.hpp"

using namespace tvvr::runtime;
using tvvr::testing::counted;
using tvvr::testing::failing_allocations;
using tvvr::testing::test_message;

namespace utf = boost::unit_test;

BOOST_AUTO_TEST_SUITE(mailboxes)

BOOST_AUTO_TEST_CASE(payloads_are_moved_never_copied_and_none_leak, *utf::timeout(30)) {
    counted::reset();
    {
        machine m({.nodes = 2});
        mailbox<test_message> box(3);
        constexpr int n = 1000;
        int received = 0, sum = 0;
        m.run([]() -> asio::awaitable<void> { co_return; },
              [&](int node) -> asio::awaitable<void> {
                  if (node == 0) {
                      for (int i = 0; i < n; ++i) co_await box.send(test_message{0, 0, i, counted{i}});
                  } else {
                      for (int i = 0; i < n; ++i) {
                          test_message msg = co_await box.receive();
                          sum += msg.payload.value;
                          ++received;
                      }
                  }
              });
        BOOST_TEST(received == n);
        BOOST_TEST(sum == n * (n - 1) / 2);
    }
    BOOST_TEST(counted::copies.load() == 0);
    BOOST_TEST(counted::live.load() == 0);
}

BOOST_AUTO_TEST_CASE(a_full_mailbox_holds_back_its_sender_at_capacity, *utf::timeout(30)) {
    constexpr std::size_t capacity = 4;
    constexpr int n = 100;
    machine m({.nodes = 2});
    mailbox<test_message> box(capacity);
    mailbox<test_message> go(1);
    std::vector<int> order;
    m.run([]() -> asio::awaitable<void> { co_return; },
          [&](int node) -> asio::awaitable<void> {
              if (node == 0) {
                  for (int i = 0; i < n; ++i) {
                      // The receiver has not started yet, so the box is exactly full here; the
                      // next send must suspend until the receiver makes room.
                      if (i == static_cast<int>(capacity)) co_await go.send(test_message{});
                      co_await box.send(test_message{0, 0, i, counted{i}});
                  }
              } else {
                  (void)co_await go.receive();
                  for (int i = 0; i < n; ++i) order.push_back((co_await box.receive()).seq);
              }
          });
    BOOST_TEST(box.max_occupancy() == capacity);
    std::vector<int> expected(n);
    for (int i = 0; i < n; ++i) expected[static_cast<std::size_t>(i)] = i;
    BOOST_TEST(order == expected);
}

BOOST_AUTO_TEST_CASE(closing_a_mailbox_with_messages_in_flight_wakes_everyone_and_leaks_nothing, *utf::timeout(30)) {
    counted::reset();
    {
        machine m({.nodes = 3});
        mailbox<test_message> box(2);
        mailbox<test_message> idle(1);
        m.on_stop([&] {
            box.close();
            idle.close();
        });
        bool caught_stop_in_sender = false;
        BOOST_CHECK_THROW(m.run(
                              [&]() -> asio::awaitable<void> {
                                  // The host fills the box and then blocks on it: nobody ever receives.
                                  try {
                                      for (int i = 0;; ++i) co_await box.send(test_message{0, host_id, i, counted{i}});
                                  } catch (const stopped&) {
                                      caught_stop_in_sender = true;
                                      throw;
                                  }
                              },
                              [&](int node) -> asio::awaitable<void> {
                                  if (node == 2) {
                                      // Fail once the host is certainly blocked: the box is full and the host's
                                      // next send cannot complete. The handshake is a message, not a sleep.
                                      while (box.max_occupancy() < box.capacity()) co_await idle.send(test_message{});
                                      throw std::runtime_error("injected failure");
                                  }
                                  (void)co_await idle.receive();  // waits for ever unless woken by close()
                                  for (;;) (void)co_await idle.receive();
                              }),
                          run_error);
        BOOST_TEST(caught_stop_in_sender);
    }
    BOOST_TEST(counted::live.load() == 0);
    BOOST_TEST(counted::copies.load() == 0);
}

// close() runs where memory has run out (a stop hook, a node's router after a failed
// allocation): it must allocate nothing. It swapped the lists into fresh local deques, and a
// libstdc++ deque allocates when it is made: under a failing allocation close() threw half done,
// the router's close_peers stopped at that slot, and a frame task waited on it for ever.
BOOST_AUTO_TEST_CASE(closing_allocates_nothing_and_destroys_the_queued_messages,
                     *utf::timeout(10) * utf::precondition(tvvr::testing::allocation_failures_available)) {
    counted::reset();
    {
        mailbox<test_message> box(4);
        asio::io_context ctx(1);
        asio::co_spawn(
            ctx,
            [&]() -> asio::awaitable<void> {
                for (int i = 0; i < 3; ++i) co_await box.send(test_message{0, host_id, i, counted{i}});
            },
            asio::detached);
        ctx.run();
        BOOST_TEST_REQUIRE(box.max_occupancy() == 3u);
        BOOST_TEST(counted::live.load() == 3);
        {
            const failing_allocations none;
            BOOST_CHECK_NO_THROW(box.close());
            BOOST_CHECK_NO_THROW(box.close());  // a second close is harmless, and allocates nothing either
        }
        BOOST_TEST(counted::live.load() == 0);  // the queued messages went with the close
        bool stopped_seen = false;
        ctx.restart();
        asio::co_spawn(
            ctx,
            [&]() -> asio::awaitable<void> {
                try {
                    (void)co_await box.receive();
                } catch (const stopped&) {
                    stopped_seen = true;
                }
            },
            asio::detached);
        ctx.run();
        BOOST_TEST(stopped_seen);
    }
    BOOST_TEST(counted::live.load() == 0);
    BOOST_TEST(counted::copies.load() == 0);
}

BOOST_AUTO_TEST_SUITE_END()
