// Read-ahead: steps come back in order with their bytes; K and the pool bound what is in memory.
#include <boost/test/unit_test.hpp>

#include <algorithm>
#include <chrono>
#include <csignal>
#include <cstring>
#include <functional>
#include <optional>
#include <string>

#include <asio/awaitable.hpp>

#include "common/error.hpp"
#include "common/out_of_memory.hpp"
#include "helpers.hpp"
#include "io/read_ahead.hpp"
#include "support/failing_new.hpp"
#include "support/forked_child.hpp"
#include "support/temp_dir.hpp"

using namespace tvvr;
using namespace tvvr::io;

namespace {

// Steps of one file: step i is [i * step_bytes, (i + 1) * step_bytes), as two pieces.
std::vector<step_spec> steps_of(const std::filesystem::path& f, int n, std::uint64_t step_bytes) {
    std::vector<step_spec> s(static_cast<std::size_t>(n));
    for (int i = 0; i < n; ++i) {
        const std::uint64_t a = static_cast<std::uint64_t>(i) * step_bytes, half = step_bytes / 3;
        s[static_cast<std::size_t>(i)].pieces = {{f, a, half}, {f, a + half, step_bytes - half}};
    }
    return s;
}

bool holds_pattern(const step_data& d, std::uint64_t step_bytes) {
    std::uint64_t at = static_cast<std::uint64_t>(d.step) * step_bytes;
    for (const auto& b : d.pieces)
        for (std::size_t i = 0; i < b.size(); ++i, ++at)
            if (b.data()[i] != test::pattern_byte(at)) return false;
    return at == static_cast<std::uint64_t>(d.step + 1) * step_bytes;
}

}  // namespace

BOOST_AUTO_TEST_SUITE(read_ahead_)

BOOST_AUTO_TEST_CASE(steps_come_back_in_order_with_their_bytes_for_every_depth) {
    test::temp_dir dir;
    const int n = 6;
    const std::uint64_t sb = 100003;
    test::write_pattern(dir / "f", sb * n);
    for (int k : {0, 1, 2, 4}) {
        asio::io_context ctx(1);
        io_manager io(ctx, {});
        read_ahead ra(io, steps_of(dir / "f", n, sb), {k, 0});
        test::run_coroutine(ctx, [&]() -> asio::awaitable<void> {
            for (int i = 0; i < n; ++i) {
                step_data d = co_await ra.next();
                BOOST_TEST(d.step == i);
                BOOST_TEST(holds_pattern(d, sb), "K=" << k << " step " << i);
                BOOST_TEST((d.read_start <= d.read_end));
                for (auto& b : d.pieces) ra.give_back(std::move(b));
            }
            BOOST_CHECK_THROW(co_await ra.next(), tvvr::error);
        });
    }
}

BOOST_AUTO_TEST_CASE(at_most_k_steps_are_read_ahead_of_the_one_asked_for) {
    test::temp_dir dir;
    const int n = 10;
    const std::uint64_t sb = 50000;
    test::write_pattern(dir / "f", sb * n);
    for (int k : {0, 1, 3}) {
        asio::io_context ctx(1);
        io_manager io(ctx, {});
        read_ahead ra(io, steps_of(dir / "f", n, sb), {k, 20});  // a pool large enough not to matter
        test::run_coroutine(ctx, [&]() -> asio::awaitable<void> {
            co_await ra.idle();
            BOOST_TEST(ra.steps_read() == k, "K=" << k << " before any next()");
            for (int i = 0; i < 3; ++i) {
                step_data d = co_await ra.next();
                co_await ra.idle();
                BOOST_TEST(ra.steps_read() == i + 1 + k, "K=" << k << " after step " << i);
                for (auto& b : d.pieces) ra.give_back(std::move(b));
            }
        });
    }
}

BOOST_AUTO_TEST_CASE(a_consumer_that_keeps_its_buffers_stops_the_reader_at_the_pool_bound) {
    test::temp_dir dir;
    const int n = 8;
    const std::uint64_t sb = 40000;
    test::write_pattern(dir / "f", sb * n);
    asio::io_context ctx(1);
    io_manager io(ctx, {});
    read_ahead ra(io, steps_of(dir / "f", n, sb), {4, 3});  // K = 4 but room for 3 steps only
    test::run_coroutine(ctx, [&]() -> asio::awaitable<void> {
        std::vector<step_data> kept;
        kept.push_back(co_await ra.next());
        co_await ra.idle();
        BOOST_TEST(ra.steps_read() == 3);  // held back by the pool, not by K
        BOOST_TEST(ra.bytes_allocated() <= ra.bytes_bound());
        kept.push_back(co_await ra.next());
        kept.push_back(co_await ra.next());
        co_await ra.idle();
        BOOST_TEST(ra.steps_read() == 3);  // all three are held by the consumer
        for (auto& b : kept[0].pieces) ra.give_back(std::move(b));
        co_await ra.idle();
        BOOST_TEST(ra.steps_read() == 4);  // one returned step makes room for exactly one more
        BOOST_TEST(ra.bytes_allocated() <= ra.bytes_bound());
        const auto d = co_await ra.next();
        BOOST_TEST(holds_pattern(d, sb));
    });
}

BOOST_AUTO_TEST_CASE(a_read_error_reaches_the_consumer_at_its_step) {
    test::temp_dir dir;
    test::write_pattern(dir / "f", 1000);
    std::vector<step_spec> s(2);
    s[0].pieces = {{dir / "f", 0, 1000}};
    s[1].pieces = {{dir / "f", 500, 1000}};  // past the end
    asio::io_context ctx(1);
    io_manager io(ctx, {});
    read_ahead ra(io, s, {1, 0});
    test::run_coroutine(ctx, [&]() -> asio::awaitable<void> {
        auto d = co_await ra.next();
        BOOST_TEST(holds_pattern(d, 1000));
        BOOST_CHECK_THROW(co_await ra.next(), tvvr::error);
    });
}

namespace {

// Exit statuses of a child that reads under failing allocations.
constexpr int child_whole = 0;       // every step came back with its bytes
constexpr int child_last_net = 1;    // die_of_memory: the last net's one line
constexpr int child_error = 3;       // the consumer got an error naming the memory
constexpr int child_wrong = 4;       // a step came back with other bytes
constexpr int child_other = 5;       // the consumer got some other error
constexpr long counting = 1L << 60;  // a plan whose failures never come: it only counts

// Reads 4 steps through a read-ahead made, run and consumed while this thread's allocations
// from the `from`-th on fail (`count` of them), as the host does: a bad_alloc escaping a handler
// ends the process through the last net (runtime/machine.cpp's loop). Then, with allocations
// working again, the consumer's shutdown: cancel, and wait until no read is in flight. Returns
// the outcome, or the allocations made when counting.
int read_under_failures(const std::filesystem::path& f, std::uint64_t sb, io_options opts, long from, long count,
                        long* made = nullptr) {
    asio::io_context ctx(1);
    std::optional<io_manager> io;
    std::optional<read_ahead> ra;
    int outcome = child_whole;
    bool done = false;
    {
        const testing::failing_allocations failing(from, count);
        try {
            io.emplace(ctx, opts);
            ra.emplace(*io, steps_of(f, 4, sb), read_ahead_options{.depth = 1, .pool_steps = 0});
            auto consume = [&]() -> asio::awaitable<void> {
                for (int i = 0; i < 4; ++i) {
                    step_data d = co_await ra->next();
                    if (!holds_pattern(d, sb)) outcome = child_wrong;
                    for (auto& b : d.pieces) ra->give_back(std::move(b));
                }
            };
            asio::co_spawn(ctx, consume(), [&](std::exception_ptr e) {
                done = true;
                if (!e) return;
                try {
                    std::rethrow_exception(e);
                } catch (const std::bad_alloc&) {
                    outcome = child_error;
                } catch (const tvvr::error& x) {
                    outcome = std::strstr(x.what(), "not enough memory") ? child_error : child_other;
                } catch (...) {
                    outcome = child_other;
                }
            });
        } catch (const std::bad_alloc&) {
            return child_error;  // not made: nothing runs, nothing to wait for
        } catch (const tvvr::error& x) {
            return std::strstr(x.what(), "not enough memory") ? child_error : child_other;
        }
        try {
            while (!done && ctx.run_one() > 0) {
            }
        } catch (const std::bad_alloc&) {
            die_of_memory(TVVR_OOM_MESSAGE("in an event loop's handler"));
        }
        if (made) *made = testing::failing_allocations::calls();
    }
    if (!done) return child_other;  // the loop ran out of work with the consumer still waiting
    ra->cancel();
    bool idle = false;
    asio::co_spawn(ctx, ra->idle(), [&](std::exception_ptr) { idle = true; });
    while (!idle && ctx.run_one() > 0) {
    }
    return outcome;
}

}  // namespace

// Allocations failing at every place in a read-ahead's life: making it, the reader's buffers and
// bookkeeping, the I/O manager's queue and its waits on the ring, the bandwidth timer and the
// pread thread's hand-back, the consumer's frames. Each placement (once, or for good) in a child,
// since the last net ends the process. The consumer gets every step whole or an error naming the
// memory, or the process ends with the last net's one line; never a wait for ever, a signal or a
// wrong byte. Before session 11, 1 of 12 placements of the app's allocation test hung in CI: the
// reader coroutine ran detached, so its bad_alloc vanished and next() waited for ever; a ring
// wait that could not be made left the backend marked as watching; a read_many that threw left
// its chunks queued or in flight, pointing into a freed frame.
BOOST_AUTO_TEST_CASE(an_allocation_failing_anywhere_in_a_read_ahead_is_an_error_or_the_last_net_never_a_hang,
                     *boost::unit_test::precondition(testing::allocation_failures_available) *
                         boost::unit_test::timeout(600)) {
    test::temp_dir dir;
    const std::uint64_t sb = 3 * 8192 + 100;  // several chunks a step at the small chunk size
    test::write_pattern(dir / "f", sb * 4);
    struct variant {
        const char* name;
        io_options opts;
    };
    const variant variants[] = {
        {"io_uring", {.backend = backend_kind::uring, .chunk_bytes = 8192, .queue_depth = 2}},
        {"pread", {.backend = backend_kind::pread, .chunk_bytes = 8192, .queue_depth = 2}},
        {"io_uring at 20 MB/s",
         {.backend = backend_kind::uring, .bandwidth_mbps = 20, .chunk_bytes = 8192, .queue_depth = 2}},
    };
    for (const auto& v : variants) {
        long made = 0;
        BOOST_TEST_REQUIRE(read_under_failures(dir / "f", sb, v.opts, counting, 1, &made) == child_whole);
        BOOST_TEST_REQUIRE(made > 20);
        int outcomes[6] = {};
        for (long from = 0; from <= made; ++from)
            for (const long count : {1L, 1L << 40}) {
                const auto r = test::in_forked_child(
                    [&] {
                        // As tvvr's main: the last net's terminate handler; and a signal is the
                        // child's end, not Boost.Test's to catch in the copy of its monitor.
                        prepare_for_out_of_memory("tvvr");
                        for (const int sig : {SIGABRT, SIGSEGV, SIGBUS, SIGFPE, SIGILL}) std::signal(sig, SIG_DFL);
                        return read_under_failures(dir / "f", sb, v.opts, from, count);
                    },
                    std::chrono::seconds(20));
                BOOST_TEST_CONTEXT(v.name << ": allocations from " << from << " of " << made << " (" << count
                                          << ") fail: " << (r.hung ? "hung" : "ended") << ", status " << r.status
                                          << ", signal " << r.signal << ", stderr: " << r.err) {
                    BOOST_TEST(!r.hung);
                    BOOST_TEST(r.signal == 0);
                    BOOST_TEST((r.status == child_whole || r.status == child_last_net || r.status == child_error));
                    if (r.status == child_last_net) {
                        BOOST_TEST(r.err.find("not enough memory") != std::string::npos);
                        BOOST_TEST(std::count(r.err.begin(), r.err.end(), '\n') == 1);
                    }
                    if (r.status >= 0 && r.status < 6) ++outcomes[r.status];
                }
            }
        BOOST_TEST_MESSAGE(v.name << ": " << made << " allocations; whole " << outcomes[child_whole] << ", errors "
                                  << outcomes[child_error] << ", last net " << outcomes[child_last_net]);
        BOOST_TEST(outcomes[child_error] > 0);  // the failures reached the consumer as errors
    }
}

BOOST_AUTO_TEST_SUITE_END()
