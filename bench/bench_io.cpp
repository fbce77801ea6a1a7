// tvvr-bench io: throughput of the I/O manager (io_uring with read-ahead K = 0, 1, 4; the pread
// thread) against a plain read() loop, on the same files in the same run, buffered and O_DIRECT.
#include <fcntl.h>
#include <unistd.h>

#include <cerrno>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include <asio/co_spawn.hpp>
#include <asio/io_context.hpp>

#include "bench_common.hpp"
#include "common/error.hpp"
#include "io/buffer.hpp"
#include "io/io_manager.hpp"
#include "io/read_ahead.hpp"

namespace tvvr::bench {
namespace {
namespace fs = std::filesystem;

struct io_bench_options {
    std::string csv, dir = "/tmp/tvvr-bench-io";
    int files = 4, repeats = 5;
    std::size_t file_mib = 64, chunk_kib = 1024;
    unsigned queue_depth = 16;
    bool drop_caches = false;
    bool buffered_only = false;  // skip the O_DIRECT rows
    bool consume = true;         // the consumer's checksum of every step (else the bytes are only read)
};

// The consumer's work on every variant: a checksum of every 8-byte word, so that all
// variants touch the bytes they read and the read-ahead has something to overlap with.
std::uint64_t checksum(const std::byte* p, std::size_t n) {
    std::uint64_t s = 0;
    for (std::size_t i = 0; i + 8 <= n; i += 8) {
        std::uint64_t w;
        std::memcpy(&w, p + i, 8);
        s += w;
    }
    return s;
}

bool try_drop_caches() {
    ::sync();
    std::ofstream f("/proc/sys/vm/drop_caches");
    if (!f) return false;
    f << "3\n";
    return static_cast<bool>(f.flush());
}

// A plain loop of read() calls of chunk bytes each, file after file.
// With `small` (cat's way), every read goes to the start of a buffer of one chunk, which stays in
// the CPU's caches, and nothing is checksummed; otherwise each file fills `buf`.
std::uint64_t plain_read(const std::vector<fs::path>& files, std::size_t file_bytes, std::size_t chunk, bool direct,
                         io::aligned_buffer& buf, bool consume, bool small = false) {
    std::uint64_t sum = 0;
    for (const auto& p : files) {
        int fd = ::open(p.c_str(), O_RDONLY | O_CLOEXEC | (direct ? O_DIRECT : 0));
        if (fd < 0 && direct) fd = ::open(p.c_str(), O_RDONLY | O_CLOEXEC);
        if (fd < 0) throw error(p.string() + ": cannot open");
        std::size_t got = 0;
        while (got < file_bytes) {
            const ssize_t n = ::read(fd, buf.data() + (small ? 0 : got), std::min(chunk, file_bytes - got));
            if (n < 0 && errno == EINTR) continue;
            if (n <= 0) {
                ::close(fd);
                throw error(p.string() + ": read failed");
            }
            got += static_cast<std::size_t>(n);
        }
        ::close(fd);
        if (consume && !small) sum += checksum(buf.data(), file_bytes);
    }
    return sum;
}

// The I/O manager through the read-ahead, each file one step.
// Set-up (ring, pool allocation) is not timed: *seconds is the time from the first next() to
// the last step consumed.
std::uint64_t manager_read(const std::vector<fs::path>& files, std::size_t file_bytes, const io::io_options& o,
                           int depth, io::backend_kind* used, double* seconds, std::vector<io::aligned_buffer>& pool, bool consume) {
    asio::io_context ctx(1);
    io::io_manager io(ctx, o);
    *used = io.backend();
    std::vector<io::step_spec> steps;
    for (const auto& p : files) steps.push_back({{{p, 0, file_bytes}}});
    // K = 0 must not start before the clock, K > 0 may not either: the reader is spawned by
    // the constructor but runs only once ctx.run() starts, after t0.
    io::read_ahead ra(io, steps, {depth, 0, true}, std::move(pool));
    std::uint64_t sum = 0;
    const double t0 = now_s();
    std::exception_ptr failure;
    asio::co_spawn(
        ctx,
        [&]() -> asio::awaitable<void> {
            for (std::size_t i = 0; i < files.size(); ++i) {
                io::step_data d = co_await ra.next();
                if (consume) sum += checksum(d.pieces[0].data(), d.pieces[0].size());
                ra.give_back(std::move(d.pieces[0]));
            }
        },
        [&](std::exception_ptr e) {
            failure = e;
            ctx.stop();
        });
    ctx.run();
    *seconds = now_s() - t0;
    pool = ra.take_pool();
    if (failure) std::rethrow_exception(failure);
    return sum;
}

void run_io_bench(const io_bench_options& o) {
    const std::size_t file_bytes = o.file_mib << 20;
    fs::create_directories(o.dir);
    std::vector<fs::path> files;
    for (int i = 0; i < o.files; ++i) {
        const fs::path p = fs::path(o.dir) / ("f" + std::to_string(i) + ".bin");
        std::error_code ec;
        if (!fs::exists(p, ec) || fs::file_size(p, ec) != file_bytes) {
            std::vector<std::uint64_t> words(file_bytes / 8);
            for (std::size_t w = 0; w < words.size(); ++w) words[w] = (w + 1) * 0x9E3779B97F4A7C15ull ^ static_cast<std::uint64_t>(i);
            std::ofstream f(p, std::ios::binary | std::ios::trunc);
            f.write(reinterpret_cast<const char*>(words.data()), static_cast<std::streamsize>(file_bytes));
        }
        files.push_back(p);
    }
    const bool can_drop = o.drop_caches && try_drop_caches();
    if (o.drop_caches && !can_drop) std::fprintf(stderr, "tvvr-bench io: cannot write /proc/sys/vm/drop_caches; caches stay warm\n");

    csv_writer csv(o.csv, "bench,variant,backend,readahead,direct,cache,file_bytes,files,total_bytes,chunk_bytes,"
                          "queue_depth,repeats,median_s,min_s,max_s,mb_per_s,ratio_to_plain");
    struct variant {
        std::string name;
        io::backend_kind kind;
        int depth;
    };
    // depth -1: the plain read() loop into a step-sized buffer; -2: cat's loop (128 KiB reads into
    // one 128 KiB buffer, buffered rows only).
    const std::vector<variant> variants = {{"plain_read", io::backend_kind::automatic, -1},
                                           {"cat_read", io::backend_kind::automatic, -2},
                                           {"manager", io::backend_kind::pread, 0},
                                           {"manager", io::backend_kind::uring, 0},
                                           {"manager", io::backend_kind::uring, 1},
                                           {"manager", io::backend_kind::uring, 4}};
    const std::uint64_t total = static_cast<std::uint64_t>(file_bytes) * files.size();
    for (bool direct : {false, true}) {
        if (direct && o.buffered_only) break;
        // interleave the variants within each repeat so drift of the machine hits them all alike
        std::vector<std::vector<double>> times(variants.size());
        // Each variant keeps its buffers across repeats, and repeat 0 is an untimed warm-up: on
        // this VM the first read into freshly allocated memory runs ~10x slower than later
        // ones, even after a memset, for read() as much as for io_uring.
        std::vector<std::vector<io::aligned_buffer>> pools(variants.size());
        std::vector<std::string> backends(variants.size());
        std::uint64_t expect = 0;
        io::aligned_buffer plain_buf(file_bytes);
        std::memset(plain_buf.data(), 0xA5, plain_buf.capacity());  // not 0: see read_ahead.cpp
        for (int r = -1; r < o.repeats; ++r)
            for (std::size_t v = 0; v < variants.size(); ++v) {
                if (can_drop) try_drop_caches();
                double seconds = 0;
                std::uint64_t sum = 0;
                if (variants[v].depth == -2) {
                    if (direct) continue;
                    const double t0 = now_s();
                    sum = plain_read(files, file_bytes, 128 << 10, false, plain_buf, false, true);
                    seconds = now_s() - t0;
                    backends[v] = "read";
                } else if (variants[v].depth < 0) {
                    const double t0 = now_s();
                    sum = plain_read(files, file_bytes, o.chunk_kib << 10, direct, plain_buf, o.consume);
                    seconds = now_s() - t0;
                    backends[v] = "read";
                } else {
                    io::io_options io;
                    io.backend = variants[v].kind;
                    io.direct = direct;
                    io.chunk_bytes = o.chunk_kib << 10;
                    io.queue_depth = o.queue_depth;
                    io::backend_kind used{};
                    sum = manager_read(files, file_bytes, io, variants[v].depth, &used, &seconds, pools[v], o.consume);
                    backends[v] = io::backend_name(used);
                }
                if (r >= 0) times[v].push_back(seconds);
                if (o.consume && variants[v].depth != -2) {
                    if (expect == 0) expect = sum;
                    if (sum != expect) throw error("tvvr-bench io: " + variants[v].name + " read different bytes");
                }
            }
        const double plain = summarize(times[0]).median;
        for (std::size_t v = 0; v < variants.size(); ++v) {
            if (times[v].empty()) continue;
            const stats s = summarize(times[v]);
            char row[512];
            std::snprintf(row, sizeof row, "io,%s,%s,%d,%d,%s,%zu,%d,%llu,%zu,%u,%d,%.6f,%.6f,%.6f,%.1f,%.3f",
                          variants[v].name.c_str(), backends[v].c_str(), std::max(0, variants[v].depth), direct ? 1 : 0,
                          direct ? "bypassed" : (can_drop ? "dropped" : "warm"), file_bytes, o.files,
                          static_cast<unsigned long long>(total), o.chunk_kib << 10, o.queue_depth, s.n, s.median,
                          s.min, s.max, static_cast<double>(total) / s.median / 1e6, plain / s.median);
            csv.row(row);
            std::printf("%-10s %-6s K=%d %-8s %8.1f MB/s  (%.2f of plain read)\n", variants[v].name.c_str(),
                        backends[v].c_str(), std::max(0, variants[v].depth), direct ? "direct" : "buffered",
                        static_cast<double>(total) / s.median / 1e6, plain / s.median);
        }
    }
}

}  // namespace

void add_io_bench(CLI::App& app, int& status) {
    auto* sub = app.add_subcommand("io", "I/O manager throughput vs a plain read() loop, buffered and O_DIRECT");
    auto o = std::make_shared<io_bench_options>();
    sub->add_option("--csv", o->csv, "CSV file to append rows to")->required();
    sub->add_option("--dir", o->dir, "where the test files are made (kept for the next run)")->capture_default_str();
    sub->add_option("--files", o->files, "files, one step each")->capture_default_str();
    sub->add_option("--file-mib", o->file_mib, "size of each file in MiB")->capture_default_str();
    sub->add_option("--repeats", o->repeats, "repeats per variant (median reported)")->capture_default_str();
    sub->add_option("--chunk-kib", o->chunk_kib, "read size per request in KiB")
        ->capture_default_str()
        ->check(CLI::Range(1, 1 << 20));
    sub->add_option("--queue-depth", o->queue_depth, "chunks in flight")
        ->capture_default_str()
        ->check(CLI::Range(1u, 4096u));
    sub->add_flag("--drop-caches", o->drop_caches, "drop the page cache before each run (needs root)");
    sub->add_flag("--buffered-only", o->buffered_only, "only the buffered rows (no O_DIRECT)");
    sub->add_flag("!--no-consume", o->consume, "read only: no checksum of each step by the consumer");
    sub->callback([o, &status] {
        run_io_bench(*o);
        status = 0;
    });
}

}  // namespace tvvr::bench
