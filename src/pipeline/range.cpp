// resolve_range(): --range, the headers, or a scan of every step through the I/O manager.
#include "pipeline/range.hpp"

#include <algorithm>
#include <atomic>
#include <cassert>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <exception>
#include <limits>
#include <system_error>
#include <thread>

#include <asio/co_spawn.hpp>
#include <asio/io_context.hpp>

#include "common/error.hpp"
#include "pipeline/range_cache.hpp"
#include "pipeline/range_scan.hpp"
#include "runtime/pinning.hpp"

namespace tvvr::pipeline {
namespace {

value_range widened(value_range r) {
    if (!(r.lo < r.hi)) r.hi = r.lo + 1.0;
    return r;
}

struct scan_outcome {
    std::vector<std::optional<value_range>> steps;  // nullopt: could not be read (skipped)
    std::string last_error;
    std::exception_ptr failure;
};

// One lane of the scan: its steps (increasing), read through a read_ahead of its own on an
// io_context of its own, run by one thread.
struct scan_lane {
    std::vector<int> which;
    bool keeps = false;  // the lane of the steps in rq.keep
    int depth = 1, pool = 2;
    io::io_options io;
    std::string last_error;  // its last skipped step's reason (--on-error skip)
    std::exception_ptr failure;
    std::vector<io::aligned_buffer> pool_left;  // keeping: its pool, for the run
};

// Reads the lane's steps in order through `ra` (its j-th step is lane.which[j]), decodes and
// scans each, and keeps the buffers of the steps asked for. Stops between steps once `stop`
// is set (another lane failed). The loop of the lane's own io_context; `steps` has a slot for
// every step of the series and this lane writes only its own steps' slots.
asio::awaitable<void> scan_steps(const series& s, const range_request& rq, io::read_ahead& ra, kept_reads* kept,
                                 scan_lane& lane, std::vector<std::optional<value_range>>& steps,
                                 std::atomic<bool>& stop) {
    bool stopped = false;
    try {
        for (const int i : lane.which) {
            // Relaxed: the flag only cuts this lane short; what the failing lane found travels
            // to the caller through its thread's join.
            if ((stopped = stop.load(std::memory_order_relaxed))) break;
            io::step_data d;
            value_range v;
            try {
                d = co_await ra.next();  // gives its buffers back itself when the read failed
                const auto raw = d.pieces[0].span();
                const std::vector<std::byte> decoded = decode_read(s, i, raw);
                v = voxel_range(decoded.empty() ? std::span<const std::byte>(raw) : std::span<const std::byte>(decoded), s.type);
            } catch (const error& e) {
                if (!rq.skip_unreadable) throw;
                lane.last_error = e.what();
                for (auto& b : d.pieces) ra.give_back(std::move(b));
                continue;
            }
            steps[static_cast<std::size_t>(i)] = v;
            if (kept && std::find(rq.keep.begin(), rq.keep.end(), i) != rq.keep.end()) {
                kept->by_step.emplace(i, std::move(d));
            } else {
                for (auto& b : d.pieces) ra.give_back(std::move(b));
            }
        }
    } catch (...) {
        lane.failure = std::current_exception();
        stop.store(true, std::memory_order_relaxed);
    }
    // Cut short, the reader is told to stop: it may be waiting for a step no one will ask for,
    // and the lane's io_context would run for as long as it waits.
    if (lane.failure || stopped) ra.cancel();
    co_await ra.idle();  // no read may be in flight when the I/O manager goes
}

// Runs one lane to its end on the calling thread. Never throws: what fails is lane.failure.
void run_lane(const series& s, const range_request& rq, kept_reads* kept, scan_lane& lane,
              std::vector<std::optional<value_range>>& steps, std::atomic<bool>& stop) {
    try {
        std::vector<io::step_spec> specs;
        for (const int i : lane.which) {
            const step_file& f = s.steps[static_cast<std::size_t>(i)];
            specs.push_back({{{f.data, f.offset, f.length}}});
        }
        asio::io_context ctx;
        io::io_manager io(ctx, lane.io);
        // No preallocation: kept buffers go to the run, the others are reused at once.
        io::read_ahead ra(io, std::move(specs), {.depth = lane.depth, .pool_steps = lane.pool, .preallocate = false});
        // scan_steps keeps its own failures; what escapes it (its last wait could not be made) is
        // one too, not a scan that passes.
        asio::co_spawn(ctx, scan_steps(s, rq, ra, lane.keeps ? kept : nullptr, lane, steps, stop),
                       [&lane](std::exception_ptr e) {
                           if (e && !lane.failure) lane.failure = e;
                       });
        ctx.run();
        if (lane.keeps && !lane.failure) lane.pool_left = ra.take_pool();
    } catch (...) {
        if (!lane.failure) lane.failure = std::current_exception();
    }
    if (lane.failure) stop.store(true, std::memory_order_relaxed);
}

// Scans the steps `which` (increasing); out.steps has a slot for every step of the series.
//
// In two lanes where the process may use two cores or more: from the page cache a step's read
// is the kernel copying it on the thread that asks, so one thread reads at the speed of one
// copy (1.3 ms per 8 MiB here) and the min/max pass waits for it; two threads, each reading
// and scanning every other step, copy at once on two cores (48 x 8 MiB: 43 against 62-84 ms,
// 2-vCPU VM). Nothing else runs yet: the scan comes before the run's first read. Each lane
// reads at half the --io-bandwidth, so together they keep to it.
//
// Memory: keeping, the lanes' buffers together are the run's pool: the kept steps and one
// buffer that cycles through the other steps per lane (rq.pool_steps >= kept + 2, two lanes);
// the lanes' pools are handed on to the run, so it faults no fresh memory for them. Else each
// lane holds K + 1 steps (one scanned, K read ahead). Either way the scan's memory does not
// grow with the series.
scan_outcome scan(const series& s, const range_request& rq, kept_reads* kept, const std::vector<int>& which) {
    const bool keeping = kept != nullptr;
    assert(!keeping || static_cast<int>(rq.keep.size()) <= std::max(0, rq.pool_steps - 2));
    const int cores = static_cast<int>(runtime::usable_cores().size());
    // Two lanes only where no step needs decoding: a decode may call into libnetcdf or HDF5,
    // which are not thread-safe (two NetCDF steps decoded at once corrupted the heap).
    const bool all_raw = std::all_of(which.begin(), which.end(), [&s](int i) { return read_as_voxels(s, i); });
    const int wanted = !all_raw ? 1 : rq.lanes > 0 ? rq.lanes : std::max(1, std::min(2, cores));
    const int lanes = std::min(wanted, static_cast<int>(which.size()));
    std::vector<scan_lane> lane(static_cast<std::size_t>(std::max(1, lanes)));
    // The kept steps go to lane 0, the others to the lanes in turn, from lane 1 when lane 0
    // has kept steps.
    std::size_t turn = keeping ? rq.keep.size() : 0;
    for (const int i : which) {
        const bool kept_step = keeping && std::find(rq.keep.begin(), rq.keep.end(), i) != rq.keep.end();
        lane[kept_step ? 0 : turn++ % lane.size()].which.push_back(i);
    }
    const int depth = std::max(1, rq.readahead);
    for (std::size_t j = 0; j < lane.size(); ++j) {
        scan_lane& l = lane[j];
        l.io = rq.io;
        if (l.io.bandwidth_mbps > 0) l.io.bandwidth_mbps /= static_cast<double>(lane.size());
        if (keeping) {
            // One lane: the run's whole pool (kept steps, and the rest read ahead into it).
            // Two: the kept steps and one more buffer in lane 0, one buffer in lane 1.
            l.keeps = j == 0;
            l.pool = lane.size() == 1 ? std::max(2, rq.pool_steps)
                                      : (l.keeps ? std::max(1, rq.pool_steps - static_cast<int>(lane.size() - 1)) : 1);
            l.depth = l.pool;
        } else {
            l.depth = depth;
            l.pool = lane.size() == 1 ? depth + 2 : depth + 1;
        }
    }
    scan_outcome out;
    out.steps.resize(static_cast<std::size_t>(s.size()));
    std::atomic<bool> stop{false};
    {
        std::vector<std::thread> threads;
        threads.reserve(lane.size() - 1);
        try {
            for (std::size_t j = 1; j < lane.size(); ++j)
                threads.emplace_back(run_lane, std::cref(s), std::cref(rq), kept, std::ref(lane[j]), std::ref(out.steps),
                                     std::ref(stop));
        } catch (const std::system_error&) {
            // No thread for a lane: lane 0 scans its steps too, after its own (below).
            for (std::size_t j = threads.size() + 1; j < lane.size(); ++j) {
                lane[0].which.insert(lane[0].which.end(), lane[j].which.begin(), lane[j].which.end());
                lane[j].which.clear();
            }
            std::sort(lane[0].which.begin(), lane[0].which.end());
        }
        run_lane(s, rq, kept, lane[0], out.steps, stop);
        for (auto& t : threads) t.join();
    }
    // A lane that stopped because another failed has no failure of its own: the first failure
    // is the run's.
    for (const scan_lane& l : lane) {
        if (l.failure && !out.failure) out.failure = l.failure;
        if (!l.last_error.empty()) out.last_error = l.last_error;
    }
    if (!out.failure && keeping)
        for (scan_lane& l : lane)
            for (auto& b : l.pool_left) kept->pool.push_back(std::move(b));
    if (out.failure) {
        if (kept) {
            kept->by_step.clear();
            kept->pool.clear();
        }
        std::rethrow_exception(out.failure);
    }
    return out;
}

}  // namespace

const char* range_source_name(range_source r) {
    switch (r) {
        case range_source::option: return "--range";
        case range_source::header: return "headers";
        case range_source::scan: return "scan";
    }
    return "?";
}

void check_range(value_range r, const std::string& what) {
    char text[96];
    std::snprintf(text, sizeof text, "%g,%g", r.lo, r.hi);
    // An infinite end maps every value to one end of the colour map (black frames, exit 0).
    if (!std::isfinite(r.lo) || !std::isfinite(r.hi) || !std::isfinite(r.hi - r.lo))
        throw error(what + ": lo and hi must be finite numbers whose difference is finite, got '" + text + "'");
    if (!(r.lo < r.hi)) throw error(what + ": expected lo,hi with lo < hi, got '" + text + "'");
}

resolved_range resolve_range(const series& s, const range_request& rq, kept_reads* kept) {
    resolved_range r;
    r.mode = rq.mode;
    if (rq.option) {
        assert(rq.option->lo < rq.option->hi && rq.mode == range_mode::series);  // check_range, make_plan
        r.range = *rq.option;
        r.source = range_source::option;
        return r;
    }
    const bool every_step_has_one =
        std::all_of(s.steps.begin(), s.steps.end(), [](const step_file& f) { return f.header_range.has_value(); });
    if (rq.mode == range_mode::series && s.header_range) {
        r.range = widened(*s.header_range);
        r.source = range_source::header;
        return r;
    }
    if (rq.mode == range_mode::per_step && every_step_has_one) {
        r.source = range_source::header;
        for (const step_file& f : s.steps) r.steps.push_back(widened(*f.header_range));
    } else {
        r.source = range_source::scan;
        const auto start = std::chrono::steady_clock::now();
        // Every step: a burst in a few middle steps must not be clipped (a sample of steps was).
        // The cache first: a step found there is not read.
        const std::size_t n = static_cast<std::size_t>(s.size());
        std::vector<std::optional<std::string>> keys(n);
        std::vector<std::optional<value_range>> known(n);
        std::vector<int> missing;
        for (std::size_t i = 0; i < n; ++i) {
            if (!rq.cache_dir.empty() && (keys[i] = step_cache_key(s, static_cast<int>(i))))
                known[i] = load_step_range(rq.cache_dir, *keys[i]);
            if (!known[i]) missing.push_back(static_cast<int>(i));
        }
        scan_outcome got;
        if (!missing.empty()) got = scan(s, rq, kept, missing);
        else got.steps.resize(n);
        for (const int i : missing) {
            const auto& v = got.steps[static_cast<std::size_t>(i)];
            const auto& key = keys[static_cast<std::size_t>(i)];
            // Stored only when the files are as they were before the read: a step rewritten
            // meanwhile is not recorded under its old identity.
            if (v && key && step_cache_key(s, i) == key) (void)store_step_range(rq.cache_dir, *key, *v);
        }
        for (std::size_t i = 0; i < n; ++i)
            if (known[i]) {
                got.steps[i] = known[i];
                r.cached.push_back(static_cast<int>(i));
            }
        value_range acc{std::numeric_limits<double>::infinity(), -std::numeric_limits<double>::infinity()};
        for (int i = 0; i < s.size(); ++i)
            if (const auto& v = got.steps[static_cast<std::size_t>(i)]) {
                r.scanned.push_back(i);
                acc.lo = std::min(acc.lo, v->lo);
                acc.hi = std::max(acc.hi, v->hi);
            }
        if (r.scanned.empty())
            throw error("the value-range scan could read none of its steps (--range lo,hi avoids the scan): " + got.last_error);
        acc = widened(acc);
        // A step the scan could not read (--on-error skip) takes the union: it is skipped when
        // the run cannot read it either.
        for (const auto& v : got.steps) r.steps.push_back(v ? widened(*v) : acc);
        r.range = acc;
        r.kept = kept ? static_cast<int>(kept->by_step.size()) : 0;
        r.scan_seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
        if (rq.mode == range_mode::series) {
            r.steps.clear();
            return r;
        }
    }
    value_range u{std::numeric_limits<double>::infinity(), -std::numeric_limits<double>::infinity()};
    for (const auto& v : r.steps) {
        u.lo = std::min(u.lo, v.lo);
        u.hi = std::max(u.hi, v.hi);
    }
    r.range = u;
    return r;
}

std::vector<std::byte> decode_read(const series& in, int step, std::span<const std::byte> raw) {
    const step_file& f = in.steps[static_cast<std::size_t>(step)];
    std::vector<std::byte> decoded;
    std::uint64_t size = raw.size();
    if (!read_as_voxels(in, step)) {
        decoded = decode_step(in, step, std::vector<std::byte>(raw.begin(), raw.end()));
        size = decoded.size();
    }
    if (size != in.voxel_bytes())
        throw tvvr::error(f.source.string() + ": holds " + std::to_string(size) + " bytes of voxels, expected " +
                          std::to_string(in.voxel_bytes()));
    return decoded;
}

}  // namespace tvvr::pipeline
