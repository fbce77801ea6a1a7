// The machine: steps through groups never mix, errors reach the caller, pinning is real.
#include <algorithm>
#include <boost/test/unit_test.hpp>

#include <atomic>
#include <stdexcept>
#include <thread>

#include "common/error.hpp"
#include "counted.hpp"
#include "runtime/machine.hpp"
#include "runtime/mailbox.hpp"
#include "runtime/partition.hpp"
#include "runtime/spawn.hpp"

using namespace tvvr::runtime;
using tvvr::testing::test_message;

namespace utf = boost::unit_test;

BOOST_AUTO_TEST_SUITE(machine_runs)

BOOST_AUTO_TEST_CASE(an_exception_on_any_node_reaches_the_caller_with_its_node, *utf::timeout(60)) {
    for (int p : {1, 2, 3, 5, 8}) {
        for (int bad = 0; bad < p; ++bad) {
            machine m({.nodes = p});
            mailbox<test_message> never(1);
            m.on_stop([&] { never.close(); });
            try {
                m.run([&]() -> asio::awaitable<void> { (void)co_await never.receive(); },
                      [&](int node) -> asio::awaitable<void> {
                          if (node == bad) throw std::runtime_error("boom on " + std::to_string(node));
                          (void)co_await never.receive();
                      });
                BOOST_FAIL("run() returned normally although node " << bad << " threw");
            } catch (const run_error& e) {
                BOOST_TEST(e.node() == bad);
                BOOST_TEST(e.message() == "boom on " + std::to_string(bad));
                BOOST_TEST(std::string(e.what()) == "node " + std::to_string(bad) + ": boom on " + std::to_string(bad));
            }
        }
    }
}

BOOST_AUTO_TEST_CASE(an_exception_on_the_host_names_the_host, *utf::timeout(30)) {
    machine m({.nodes = 2});
    mailbox<test_message> never(1);
    m.on_stop([&] { never.close(); });
    try {
        m.run(
            [&]() -> asio::awaitable<void> {
                throw tvvr::error("data/x.raw: truncated");
                co_return;
            },
            [&](int) -> asio::awaitable<void> { (void)co_await never.receive(); });
        BOOST_FAIL("no error");
    } catch (const run_error& e) {
        BOOST_TEST(e.node() == host_id);
        BOOST_TEST(std::string(e.what()) == "host: data/x.raw: truncated");
    }
}

BOOST_AUTO_TEST_CASE(a_stop_request_ends_a_run_without_an_error, *utf::timeout(30)) {
    machine m({.nodes = 3});
    mailbox<test_message> never(1);
    m.on_stop([&] { never.close(); });
    // Atomic: the nodes run on their own threads and may wake at the same moment (ThreadSanitizer
    // caught the plain int); relaxed is enough, run() joins every thread before it is read.
    std::atomic<int> woken{0};
    m.run(
        [&]() -> asio::awaitable<void> {
            m.request_stop();
            co_return;
        },
        [&](int) -> asio::awaitable<void> {
            try {
                (void)co_await never.receive();
            } catch (const stopped&) {
                woken.fetch_add(1, std::memory_order_relaxed);
            }
        });
    BOOST_TEST(m.stop_requested());
    BOOST_TEST(woken.load(std::memory_order_relaxed) == 3);  // every node was waiting, or found the box closed
}

BOOST_AUTO_TEST_CASE(run_on_runs_a_stage_on_the_other_node_and_brings_back_its_result, *utf::timeout(30)) {
    machine m({.nodes = 2});
    std::thread::id node1_thread, stage_thread, resumed_on;
    std::thread::id node0_thread;
    int result = 0;
    bool rethrown = false;
    m.run([]() -> asio::awaitable<void> { co_return; },
          [&](int node) -> asio::awaitable<void> {
              if (node == 1) {
                  node1_thread = std::this_thread::get_id();
                  co_return;
              }
              node0_thread = std::this_thread::get_id();
              result = co_await run_on(m.node_context(1), [&]() -> asio::awaitable<int> {
                  stage_thread = std::this_thread::get_id();
                  co_return 42;
              }());
              resumed_on = std::this_thread::get_id();
              try {
                  co_await run_on(m.node_context(1), []() -> asio::awaitable<void> {
                      throw std::runtime_error("stage failed");
                      co_return;
                  }());
              } catch (const std::runtime_error& e) {
                  rethrown = std::string(e.what()) == "stage failed";
              }
          });
    BOOST_TEST(result == 42);
    BOOST_TEST((stage_thread == node1_thread));
    BOOST_TEST((resumed_on == node0_thread));
    BOOST_TEST(rethrown);
}

BOOST_AUTO_TEST_CASE(nodes_pinned_where_they_fit_report_one_distinct_core_each, *utf::timeout(30)) {
    const auto cores = usable_cores();
    for (int p = 1; p <= static_cast<int>(cores.size()); ++p) {
        machine m({.nodes = p, .pin = pin_mode::automatic});
        m.run([]() -> asio::awaitable<void> { co_return; }, [](int) -> asio::awaitable<void> { co_return; });
        BOOST_TEST(m.distinct_cores());
        BOOST_TEST(m.placement_note().empty());
        std::vector<int> seen;
        for (int i = 0; i < p; ++i) {
            const auto& placed = m.placement(i);
            BOOST_TEST(placed.affinity == std::vector<int>{placed.requested_core});
            seen.push_back(placed.requested_core);
        }
        std::sort(seen.begin(), seen.end());
        BOOST_TEST((std::adjacent_find(seen.begin(), seen.end()) == seen.end()));
    }
}

BOOST_AUTO_TEST_CASE(more_nodes_than_cores_run_unpinned_and_say_so, *utf::timeout(30)) {
    const int p = static_cast<int>(usable_cores().size()) + 3;
    machine m({.nodes = p, .pin = pin_mode::automatic});
    m.run([]() -> asio::awaitable<void> { co_return; }, [&](int) -> asio::awaitable<void> { co_return; });
    BOOST_TEST(!m.distinct_cores());
    BOOST_TEST(m.placement_note().find("nodes share cores") != std::string::npos);
    for (int i = 0; i < p; ++i) BOOST_TEST(m.placement(i).requested_core == -1);
}

BOOST_AUTO_TEST_SUITE_END()

BOOST_AUTO_TEST_SUITE(partitions)

BOOST_AUTO_TEST_CASE(groups_are_contiguous_and_frames_go_round_robin) {
    partition part(8, 4);
    BOOST_TEST(part.group_size() == 2);
    BOOST_TEST(part.group_of(5) == 2);
    BOOST_TEST(part.rank_of(5) == 1);
    BOOST_TEST(part.node_of(3, 1) == 7);
    BOOST_TEST(part.group_for_frame(9) == 1);
}

BOOST_AUTO_TEST_SUITE_END()
