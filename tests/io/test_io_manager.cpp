// The I/O manager: both backends deliver the file's exact bytes; short files are clear errors.
#include <boost/test/unit_test.hpp>

#include <cerrno>
#include <chrono>
#include <random>
#include <string>

#include <asio/awaitable.hpp>
#include <asio/use_awaitable.hpp>

#include "common/error.hpp"
#include "helpers.hpp"
#include "io/io_manager.hpp"
#include "support/temp_dir.hpp"
#include "support/uring_probe.hpp"

using namespace tvvr;
using namespace tvvr::io;
namespace utf = boost::unit_test;

namespace {

struct span_req {
    std::uint64_t offset, length;
};

// Reads every request with `opts` and checks each against the pattern; returns the backend used.
backend_kind read_and_check(const std::filesystem::path& file, io_options opts, const std::vector<span_req>& reqs,
                            int fake_ring_errno = 0) {
    asio::io_context ctx(1);
    io_manager io(ctx, opts, fake_ring_errno);
    test::run_coroutine(ctx, [&]() -> asio::awaitable<void> {
        for (const auto& r : reqs) {
            std::vector<std::byte> dst(r.length);
            co_await io.read(file, r.offset, dst);
            std::uint64_t bad = r.length;
            for (std::uint64_t i = 0; i < r.length && bad == r.length; ++i)
                if (dst[i] != test::pattern_byte(r.offset + i)) bad = i;
            BOOST_TEST(bad == r.length, backend_name(io.backend()) << (opts.direct ? " direct" : "")
                                                                   << ": offset " << r.offset << " length "
                                                                   << r.length << ": first wrong byte " << bad);
        }
    });
    BOOST_TEST(io.bytes_read() > 0u);
    return io.backend();
}

std::vector<span_req> random_requests(std::uint64_t file_size, int n) {
    std::mt19937_64 rng(42);
    std::vector<span_req> r{{0, file_size}, {1, 4095}, {4095, 4097}, {0, 1}};
    for (int i = 0; i < n; ++i) {
        const std::uint64_t off = rng() % file_size;
        const std::uint64_t len = 1 + rng() % std::min<std::uint64_t>(file_size - off, 700000);
        r.push_back({off, len});
    }
    return r;
}

std::string short_file_error(const std::filesystem::path& file, io_options opts, std::uint64_t off, std::uint64_t len) {
    asio::io_context ctx(1);
    io_manager io(ctx, opts);
    try {
        test::run_coroutine(ctx, [&]() -> asio::awaitable<void> {
            std::vector<std::byte> dst(len);
            co_await io.read(file, off, dst);
        });
    } catch (const tvvr::error& e) {
        return e.what();
    }
    return "(no error)";
}

}  // namespace

BOOST_AUTO_TEST_SUITE(io_manager_)

void check_exact_bytes_at_random_offsets(backend_kind kind) {
    test::temp_dir dir;
    const std::uint64_t size = 3 * 1000 * 1000 + 123;  // not a multiple of 4096 or of the chunk
    const auto file = dir / "pattern.bin";
    test::write_pattern(file, size);
    const auto reqs = random_requests(size, 40);
    for (bool direct : {false, true}) {
        io_options o;
        o.backend = kind;
        o.direct = direct;
        o.chunk_bytes = 64 * 1024 + 100;  // rounded to 68 KiB: many chunks per read
        o.queue_depth = 8;
        BOOST_TEST_INFO(backend_name(kind) << (direct ? " direct" : " buffered"));
        BOOST_TEST((read_and_check(file, o, reqs) == kind));
    }
}

BOOST_AUTO_TEST_CASE(uring_delivers_the_exact_bytes_at_random_offsets_and_lengths,
                     *utf::precondition(test::needs_io_uring)) {
    check_exact_bytes_at_random_offsets(backend_kind::uring);
}

BOOST_AUTO_TEST_CASE(pread_delivers_the_exact_bytes_at_random_offsets_and_lengths) {
    check_exact_bytes_at_random_offsets(backend_kind::pread);
}

BOOST_AUTO_TEST_CASE(several_pieces_of_several_files_complete_together) {
    test::temp_dir dir;
    test::write_pattern(dir / "a", 500000);
    test::write_pattern(dir / "b", 300001);
    asio::io_context ctx(1);
    io_options o;
    o.chunk_bytes = 4096;
    o.queue_depth = 4;
    io_manager io(ctx, o);
    std::vector<std::byte> x(200000), y(300001), z(10);
    // built outside the coroutine: a braced list inside one trips a GCC 12 bug
    const std::vector<read_piece> pieces{{dir / "a", 123, x}, {dir / "b", 0, y}, {dir / "a", 499990, z}};
    test::run_coroutine(ctx, [&]() -> asio::awaitable<void> { co_await io.read_many(pieces); });
    bool ok = true;
    for (std::size_t i = 0; i < x.size(); ++i) ok = ok && x[i] == test::pattern_byte(123 + i);
    for (std::size_t i = 0; i < y.size(); ++i) ok = ok && y[i] == test::pattern_byte(i);
    for (std::size_t i = 0; i < z.size(); ++i) ok = ok && z[i] == test::pattern_byte(499990 + i);
    BOOST_TEST(ok);
    BOOST_TEST(io.bytes_read() == 200000u + 300001u + 10u);
}

void check_short_file_error(backend_kind kind) {
    test::temp_dir dir;
    const auto file = dir / "short.bin";
    test::write_pattern(file, 10000);
    for (bool direct : {false, true}) {
        io_options o;
        o.backend = kind;
        o.direct = direct;
        o.chunk_bytes = 4096;
        const auto e = short_file_error(file, o, 5000, 8000);
        BOOST_TEST_INFO(backend_name(kind) << (direct ? " direct" : ""));
        BOOST_TEST(
            e.find(file.string() + ": file is shorter than asked: 8000 bytes at offset 5000") != std::string::npos, e);
        BOOST_TEST(e.find("the file has 10000") != std::string::npos, e);
    }
    io_options o;
    o.backend = kind;
    const auto missing = short_file_error(dir / "missing.bin", o, 0, 10);
    BOOST_TEST(missing.find("missing.bin: cannot open") != std::string::npos, missing);
}

BOOST_AUTO_TEST_CASE(with_uring_a_file_shorter_than_asked_is_an_error_naming_file_offset_and_sizes,
                     *utf::precondition(test::needs_io_uring)) {
    check_short_file_error(backend_kind::uring);
}

BOOST_AUTO_TEST_CASE(with_pread_a_file_shorter_than_asked_is_an_error_naming_file_offset_and_sizes) {
    check_short_file_error(backend_kind::pread);
}

BOOST_AUTO_TEST_CASE(automatic_falls_back_to_pread_when_ring_setup_is_refused_and_reads_the_same_bytes) {
    test::temp_dir dir;
    const auto file = dir / "p.bin";
    test::write_pattern(file, 777777);
    for (int e : {EPERM, ENOSYS, EINVAL}) {
        BOOST_TEST((read_and_check(file, {}, random_requests(777777, 10), e) == backend_kind::pread));
    }
    // asked for explicitly, or failing for another reason, it is an error
    asio::io_context ctx(1);
    io_options u;
    u.backend = backend_kind::uring;
    BOOST_CHECK_THROW(io_manager(ctx, u, EPERM), tvvr::error);
    BOOST_CHECK_THROW(io_manager(ctx, {}, ENOMEM), tvvr::error);
    // unfaked, automatic is io_uring exactly where the kernel lets a ring be set up (probed
    // directly with liburing)
    io_manager real(ctx, {});
    const backend_kind expected = test::kernel_has_io_uring() ? backend_kind::uring : backend_kind::pread;
    BOOST_TEST((real.backend() == expected));
}

BOOST_AUTO_TEST_CASE(backend_names_parse_back_to_their_kinds) {
    for (auto k : {backend_kind::automatic, backend_kind::uring, backend_kind::pread})
        BOOST_TEST((value_in(backend_kind_names, backend_name(k)) == k));
    BOOST_TEST(!value_in(backend_kind_names, "aio").has_value());
}

// Registration needs RLIMIT_MEMLOCK room on older kernels; where it is refused the reads still
// work with plain reads into the same buffers (checked by the tests above). The oracle is a
// probe that registers the same buffers (queue depth of them, one chunk each) with liburing
// directly: the manager must register exactly when the kernel allows it.
BOOST_AUTO_TEST_CASE(direct_reads_register_their_bounce_buffers_exactly_when_the_kernel_allows,
                     *utf::precondition(test::needs_io_uring)) {
    asio::io_context ctx(1);
    io_options o;
    o.backend = backend_kind::uring;
    o.direct = true;
    o.chunk_bytes = 1 << 16;
    io_manager io(ctx, o);
    const bool allowed = test::kernel_registers_buffers(o.queue_depth, o.chunk_bytes);
    BOOST_TEST(io.buffers_registered() == allowed);
}

BOOST_AUTO_TEST_SUITE_END()

BOOST_AUTO_TEST_SUITE(io_manager_limits)

// The bucket's rate is tested exactly with a fake clock (test_token_bucket.cpp); this checks the
// wiring on a real clock, with the only bound that holds on any machine: a limited read can
// never beat the limit (a busy machine only makes it slower).
void check_bandwidth_limit(backend_kind kind) {
    test::temp_dir dir;
    const std::uint64_t size = 12 * 1000 * 1000;
    test::write_pattern(dir / "f", size);
    {
        asio::io_context ctx(1);
        io_options o;
        o.backend = kind;
        o.bandwidth_mbps = 200;
        o.chunk_bytes = 1 << 20;
        io_manager io(ctx, o);
        std::vector<std::byte> dst(size);
        const auto t0 = std::chrono::steady_clock::now();
        test::run_coroutine(ctx, [&]() -> asio::awaitable<void> { co_await io.read(dir / "f", 0, dst); });
        const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
        // the bucket charges a chunk when it is submitted: the first (the burst) and the last
        // chunk are not waited for, so 2 chunks' worth of bytes can pass without delay
        const double floor = static_cast<double>(size - 2 * o.chunk_bytes) / 200e6;
        BOOST_TEST(s >= floor, backend_name(kind) << ": " << s << " s, the limit allows no less than " << floor);
        BOOST_TEST((dst[size - 1] == test::pattern_byte(size - 1)));
    }
}

BOOST_AUTO_TEST_CASE(a_bandwidth_limited_uring_read_is_never_faster_than_the_limit,
                     *utf::precondition(test::needs_io_uring)) {
    check_bandwidth_limit(backend_kind::uring);
}

BOOST_AUTO_TEST_CASE(a_bandwidth_limited_pread_read_is_never_faster_than_the_limit) {
    check_bandwidth_limit(backend_kind::pread);
}

BOOST_AUTO_TEST_SUITE_END()
