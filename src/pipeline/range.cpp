// resolve_range(): --range, the headers, or a scan of every step through the I/O manager.
#include "pipeline/range.hpp"

#include <algorithm>
#include <cassert>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <exception>
#include <limits>

#include <asio/co_spawn.hpp>
#include <asio/io_context.hpp>

#include "common/error.hpp"
#include "pipeline/range_cache.hpp"
#include "pipeline/range_scan.hpp"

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

// Reads the steps `which` in order through `ra` (its j-th step is which[j]), decodes and scans
// each, and keeps the buffers of the steps asked for. The host's loop of the scan's own
// io_context; `out` and `which` outlive it.
asio::awaitable<void> scan_steps(const series& s, const range_request& rq, io::read_ahead& ra, kept_reads* kept,
                                 const std::vector<int>& which, scan_outcome& out) {
    try {
        for (const int i : which) {
            io::step_data d;
            value_range v;
            try {
                d = co_await ra.next();  // gives its buffers back itself when the read failed
                const auto raw = d.pieces[0].span();
                const std::vector<std::byte> decoded = decode_read(s, i, raw);
                v = voxel_range(decoded.empty() ? std::span<const std::byte>(raw) : std::span<const std::byte>(decoded), s.type);
            } catch (const error& e) {
                if (!rq.skip_unreadable) throw;
                out.last_error = e.what();
                for (auto& b : d.pieces) ra.give_back(std::move(b));
                continue;
            }
            out.steps[static_cast<std::size_t>(i)] = v;
            if (kept && std::find(rq.keep.begin(), rq.keep.end(), i) != rq.keep.end()) {
                kept->by_step.emplace(i, std::move(d));
            } else {
                for (auto& b : d.pieces) ra.give_back(std::move(b));
            }
        }
    } catch (...) {
        out.failure = std::current_exception();
    }
    if (out.failure) ra.cancel();
    co_await ra.idle();  // no read may be in flight when the I/O manager goes
}

// Scans the steps `which` (increasing); out.steps has a slot for every step of the series.
scan_outcome scan(const series& s, const range_request& rq, kept_reads* kept, const std::vector<int>& which) {
    std::vector<io::step_spec> specs;
    for (const int i : which) {
        const step_file& f = s.steps[static_cast<std::size_t>(i)];
        specs.push_back({{{f.data, f.offset, f.length}}});
    }
    const bool keeping = kept != nullptr;
    // Keeping, the pool is the run's: the kept steps and two buffers that cycle through the
    // others. Else the run's K steps ahead (at least one, so decoding and scanning overlap the
    // next read). Either way the scan's memory does not grow with the series.
    assert(!keeping || static_cast<int>(rq.keep.size()) <= std::max(0, rq.pool_steps - 2));
    const int depth = std::max(1, rq.readahead);
    const int pool = keeping ? std::max(2, rq.pool_steps) : depth + 2;
    asio::io_context ctx;
    scan_outcome out;
    out.steps.resize(static_cast<std::size_t>(s.size()));
    {
        io::io_manager io(ctx, rq.io);
        // No preallocation: kept buffers go to the run, the others are reused at once.
        io::read_ahead ra(io, std::move(specs),
                          {.depth = keeping ? pool : depth, .pool_steps = pool, .preallocate = false});
        // scan_steps keeps its own failures; what escapes it (its last wait could not be made) is
        // one too, not a scan that passes.
        asio::co_spawn(ctx, scan_steps(s, rq, ra, keeping ? kept : nullptr, which, out), [&out](std::exception_ptr e) {
            if (e && !out.failure) out.failure = e;
        });
        ctx.run();
        if (keeping && !out.failure) kept->pool = ra.take_pool();
    }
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
