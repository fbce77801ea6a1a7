// Read-ahead: steps come back in order with their bytes; K and the pool bound what is in memory.
#include <boost/test/unit_test.hpp>

#include <asio/awaitable.hpp>

#include "common/error.hpp"
#include "helpers.hpp"
#include "io/read_ahead.hpp"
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

BOOST_AUTO_TEST_SUITE_END()
