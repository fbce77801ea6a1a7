// Many steps flowing through L groups at once, for P = 1..8: per-sender FIFO order holds and
// messages of different steps never reach each other's coroutines.
#include <boost/test/unit_test.hpp>
#include <map>
#include <memory>

#include "common/divisors.hpp"
#include "counted.hpp"
#include "runtime/machine.hpp"
#include "runtime/mailbox.hpp"
#include "runtime/partition.hpp"

using namespace tvvr::runtime;
using tvvr::testing::counted;
using tvvr::testing::test_message;

namespace utf = boost::unit_test;

namespace {

enum kind { from_host = 0, ring = 1 };

struct observed {
    int reports = 0;
    int fifo_violations = 0;
    int mixed_steps = 0;
    int wrong_group = 0;
    observed& operator+=(const observed& o) {
        reports += o.reports;
        fifo_violations += o.fifo_violations;
        mixed_steps += o.mixed_steps;
        wrong_group += o.wrong_group;
        return *this;
    }
};

// The traffic of the pipeline in miniature. The host sends step s to every node of group
// s mod L. Each node's router receives its mailbox and starts one coroutine per step, which
// passes a ring message to the next node of its group (as compositing does), waits for the one
// from the previous node, and reports to the host. The flow of one step is acyclic and every
// router drains its mailbox without blocking, so the run cannot deadlock.
observed run_stress(int p, int l, int steps) {
    const partition part(p, l);
    const int gs = part.group_size();
    machine m({.nodes = p});
    std::vector<std::unique_ptr<mailbox<test_message>>> inbox;
    for (int i = 0; i < p; ++i) inbox.push_back(std::make_unique<mailbox<test_message>>(4));
    mailbox<test_message> host_inbox(8);
    m.on_stop([&] {
        for (auto& b : inbox) b->close();
        host_inbox.close();
    });
    // What the host's collector saw; written on the host's thread only.
    observed host_seen;

    // Node-local state, touched only by its node's thread; each node counts what it sees in its
    // own `seen`, summed on the caller's thread after run() has joined every thread.
    struct node_state {
        std::map<int, std::unique_ptr<mailbox<test_message>>> slot;  // ring message by step
        std::map<int, int> last_seq_from;                            // FIFO check per sender
        int ring_seq = 0, report_seq = 0;
        observed seen;
    };
    std::vector<node_state> state(static_cast<std::size_t>(p));

    auto step_on_node = [&](int node, int step) -> asio::awaitable<void> {
        node_state& st = state[static_cast<std::size_t>(node)];
        const int g = part.group_of(node), r = part.rank_of(node);
        const int next = part.node_of(g, (r + 1) % gs);
        co_await inbox[static_cast<std::size_t>(next)]->send(test_message{step, node, st.ring_seq++, counted{ring}});
        auto& slot = st.slot[step];
        if (!slot) slot = std::make_unique<mailbox<test_message>>(1);
        test_message got = co_await slot->receive();
        st.slot.erase(step);
        const int prev = part.node_of(g, (r + gs - 1) % gs);
        if (got.step != step || got.from != prev) ++st.seen.mixed_steps;
        co_await host_inbox.send(test_message{step, node, st.report_seq++, counted{}});
    };

    // Named, not a temporary: a coroutine lambda's captures live in the closure, which must
    // outlive the coroutine.
    auto collect = [&]() -> asio::awaitable<void> {
        std::map<int, int> last;
        for (int i = 0; i < steps * gs; ++i) {
            test_message rep = co_await host_inbox.receive();
            auto [it, fresh] = last.try_emplace(rep.from, -1);
            if (rep.seq != it->second + 1) ++host_seen.fifo_violations;
            it->second = rep.seq;
            if (part.group_of(rep.from) != part.group_for_frame(rep.step)) ++host_seen.wrong_group;
            ++host_seen.reports;
        }
    };
    m.run(
        [&]() -> asio::awaitable<void> {
            m.spawn(host_id, collect());
            std::vector<int> seq(static_cast<std::size_t>(p), 0);
            for (int s = 0; s < steps; ++s) {
                const int g = part.group_for_frame(s);
                for (int r = 0; r < gs; ++r) {
                    const int n = part.node_of(g, r);
                    co_await inbox[static_cast<std::size_t>(n)]->send(
                        test_message{s, host_id, seq[static_cast<std::size_t>(n)]++, counted{from_host}});
                }
            }
        },
        [&](int node) -> asio::awaitable<void> {
            node_state& st = state[static_cast<std::size_t>(node)];
            const int mine = (steps + l - 1 - part.group_of(node)) / l;  // steps of this node's group
            for (int i = 0; i < 2 * mine; ++i) {
                test_message msg = co_await inbox[static_cast<std::size_t>(node)]->receive();
                auto [it, fresh] = st.last_seq_from.try_emplace(msg.from, -1);
                if (msg.seq != it->second + 1) ++st.seen.fifo_violations;
                it->second = msg.seq;
                if (msg.payload.value == from_host) {
                    if (part.group_for_frame(msg.step) != part.group_of(node)) ++st.seen.wrong_group;
                    m.spawn(node, step_on_node(node, msg.step));
                } else {
                    auto& slot = st.slot[msg.step];
                    if (!slot) slot = std::make_unique<mailbox<test_message>>(1);
                    co_await slot->send(std::move(msg));  // capacity 1, one ring message per step: never waits
                }
            }
        });
    observed seen = host_seen;
    for (const node_state& st : state) seen += st.seen;
    return seen;
}

}  // namespace

BOOST_AUTO_TEST_SUITE(stress)

BOOST_AUTO_TEST_CASE(steps_through_groups_never_mix_and_every_sender_stays_in_order, *utf::timeout(240)) {
    constexpr int steps = 120;
    for (int p : {1, 2, 3, 4, 5, 7, 8}) {
        for (int l : tvvr::divisors(p)) {
            counted::reset();
            const observed seen = run_stress(p, l, steps);
            BOOST_TEST_CONTEXT("P = " << p << ", L = " << l) {
                BOOST_TEST(seen.reports == steps * (p / l));
                BOOST_TEST(seen.fifo_violations == 0);
                BOOST_TEST(seen.mixed_steps == 0);
                BOOST_TEST(seen.wrong_group == 0);
                BOOST_TEST(counted::copies.load() == 0);
                BOOST_TEST(counted::live.load() == 0);
            }
        }
    }
}

BOOST_AUTO_TEST_SUITE_END()
