// The read-ahead's reader coroutine and the buffer pool it fills from.
#include "io/read_ahead.hpp"

#include "common/memory.hpp"

#include <algorithm>
#include <cassert>
#include <cstring>

#include <asio/co_spawn.hpp>
#include <asio/detached.hpp>

#include "common/error.hpp"
#include "runtime/mailbox.hpp"

namespace tvvr::io {

std::uint64_t step_spec::bytes() const {
    std::uint64_t n = 0;
    for (const auto& p : pieces) n += p.length;
    return n;
}

struct read_ahead::state {
    state(io_manager& m, asio::any_io_executor ex) : io(m), changed(ex) {}
    io_manager& io;
    std::vector<step_spec> steps;
    read_ahead_options opts;
    std::uint64_t bound = 0;
    int next_read = 0;     // the reader's next step
    int next_consume = 0;  // next() returns this one
    int requested = 0;     // steps asked for by next() so far
    bool reading = false, stop = false;
    std::uint64_t in_use = 0;          // bytes of buffers not in the free list
    std::uint64_t pooled = 0;          // bytes of buffers in the free list
    std::vector<aligned_buffer> free;  // for reuse
    std::map<int, step_data> ready;
    std::map<int, std::exception_ptr> failed;
    // The reader's own failure (out of memory for a buffer, a map node, its wait): it has ended,
    // and every step it did not read fails with this.
    std::exception_ptr broken;
    runtime::event changed;  // any of the above changed

    bool may_read(int i) const {
        return !stop && i < static_cast<int>(steps.size()) && i < requested + opts.depth &&
               in_use + steps[static_cast<std::size_t>(i)].bytes() <= bound;
    }

    // A buffer of n bytes from the free list (the smallest that fits) or new; the free list
    // shrinks first so that allocated bytes stay within the bound.
    aligned_buffer take(std::uint64_t n) {
        auto best = free.end();
        for (auto it = free.begin(); it != free.end(); ++it)
            if (it->capacity() >= n && (best == free.end() || it->capacity() < best->capacity())) best = it;
        aligned_buffer b;
        if (best != free.end()) {
            b = std::move(*best);
            free.erase(best);
            pooled -= b.capacity();
        } else {
            const std::uint64_t cap = (n + direct_alignment - 1) / direct_alignment * direct_alignment;
            while (!free.empty() && in_use + pooled + cap > bound) {
                pooled -= free.back().capacity();
                free.pop_back();
            }
            b = allocating("a read-ahead buffer", cap, [&] { return aligned_buffer(static_cast<std::size_t>(n)); });
        }
        b.resize(static_cast<std::size_t>(n));
        in_use += b.capacity();
        return b;
    }
};

namespace {

// Runs detached: whatever ends it must reach the consumer through `broken`, or next() (and idle())
// would wait for ever for a step no one reads, as they did before session 11 when an allocation
// failed in the reader (tests/io's allocation sweep).
asio::awaitable<void> read_steps(read_ahead::state* st);

asio::awaitable<void> reader(std::shared_ptr<read_ahead::state> st) {
    try {
        co_await read_steps(st.get());
    } catch (...) {
        st->broken = std::current_exception();  // no allocation: the exception exists already
        st->reading = false;                    // no read of its own is in flight (read_many waits for them)
    }
    st->changed.notify_all();
}

asio::awaitable<void> read_steps(read_ahead::state* st) {
    while (!st->stop && st->next_read < static_cast<int>(st->steps.size())) {
        const int i = st->next_read;
        if (st->ready.count(i)) {  // preloaded
            ++st->next_read;
            continue;
        }
        if (!st->may_read(i)) {
            st->changed.notify_all();  // tells idle() the reader waits
            co_await st->changed.wait();
            continue;
        }
        step_data d;
        d.step = i;
        std::vector<read_piece> pieces;
        for (const auto& p : st->steps[static_cast<std::size_t>(i)].pieces) {
            d.pieces.push_back(st->take(p.length));
            pieces.push_back({p.path, p.offset, d.pieces.back().span()});
        }
        st->reading = true;
        d.read_start = std::chrono::steady_clock::now();
        try {
            co_await st->io.read_many(std::move(pieces));
        } catch (...) {
            st->failed[i] = std::current_exception();
        }
        d.read_end = std::chrono::steady_clock::now();
        st->reading = false;
        st->ready.emplace(i, std::move(d));
        ++st->next_read;
        st->changed.notify_all();
    }
}

}  // namespace

read_ahead::read_ahead(io_manager& io, std::vector<step_spec> steps, read_ahead_options opts,
                       std::vector<aligned_buffer> pool, std::map<int, step_data> preloaded) {
    assert(opts.depth >= 0);  // the plan checks --readahead
    if (opts.pool_steps <= 0) opts.pool_steps = opts.depth + 2;
    st_ = std::make_shared<state>(io, io.context().get_executor());
    std::uint64_t largest = 0;
    for (const auto& s : steps) {
        std::uint64_t cap = 0;  // buffers are rounded up to the alignment
        for (const auto& p : s.pieces) cap += (p.length + direct_alignment - 1) / direct_alignment * direct_alignment;
        largest = std::max(largest, cap);
    }
    st_->steps = std::move(steps);
    st_->opts = opts;
    st_->bound = largest * static_cast<std::uint64_t>(opts.pool_steps);
    for (auto& [i, d] : preloaded) {
        assert(i >= 0 && i < static_cast<int>(st_->steps.size()));
        for (const auto& b : d.pieces) st_->in_use += b.capacity();
        st_->ready.emplace(i, std::move(d));
    }
    assert(st_->in_use <= st_->bound);
    for (auto& b : pool) {
        if (!b || st_->in_use + st_->pooled + b.capacity() > st_->bound) continue;  // what does not fit is freed
        st_->pooled += b.capacity();
        st_->free.push_back(std::move(b));
    }
    if (opts.preallocate && !st_->steps.empty()) {
        const auto& big = *std::max_element(st_->steps.begin(), st_->steps.end(),
                                            [](const step_spec& a, const step_spec& b) { return a.bytes() < b.bytes(); });
        for (int i = 0; i < opts.pool_steps; ++i)
            for (const auto& p : big.pieces) {
                if (st_->in_use + st_->pooled + p.length > st_->bound) break;
                aligned_buffer b(static_cast<std::size_t>(p.length));
                std::memset(b.data(), 0xA5, b.capacity());  // not 0: the kernel may give zero-filled huge pages back (THP shrinker)
                st_->pooled += b.capacity();
                st_->free.push_back(std::move(b));
            }
    }
    asio::co_spawn(io.context(), reader(st_), asio::detached);
}

void read_ahead::cancel() {
    st_->stop = true;
    st_->changed.notify_all();
    st_->io.cancel();  // a throttled read in flight must not keep the run alive
}

read_ahead::~read_ahead() {
    st_->stop = true;
    st_->changed.notify_all();
}

asio::awaitable<step_data> read_ahead::next() {
    auto st = st_;
    const int i = st->next_consume;
    if (i >= static_cast<int>(st->steps.size()))
        throw error("read-ahead: all " + std::to_string(st->steps.size()) + " steps have been returned");
    st->requested = std::max(st->requested, i + 1);
    st->changed.notify_all();
    while (!st->ready.count(i)) {
        if (st->stop) throw runtime::stopped{};
        if (st->broken) std::rethrow_exception(st->broken);
        co_await st->changed.wait();
    }
    step_data d = std::move(st->ready.at(i));
    st->ready.erase(i);
    ++st->next_consume;
    if (auto f = st->failed.find(i); f != st->failed.end()) {
        auto e = f->second;
        st->failed.erase(f);
        for (auto& b : d.pieces) give_back(std::move(b));
        std::rethrow_exception(e);
    }
    co_return d;
}

void read_ahead::give_back(aligned_buffer buffer) {
    if (!buffer) return;
    auto& st = *st_;
    st.in_use -= std::min<std::uint64_t>(st.in_use, buffer.capacity());
    st.pooled += buffer.capacity();
    st.free.push_back(std::move(buffer));
    st.changed.notify_all();
}

asio::awaitable<void> read_ahead::idle() {
    auto st = st_;
    while (!st->broken && (st->reading || st->may_read(st->next_read))) co_await st->changed.wait();
}

std::vector<aligned_buffer> read_ahead::take_pool() {
    st_->pooled = 0;
    return std::move(st_->free);
}

int read_ahead::size() const { return static_cast<int>(st_->steps.size()); }
int read_ahead::steps_read() const { return st_->next_read; }
std::uint64_t read_ahead::bytes_allocated() const { return st_->in_use + st_->pooled; }
std::uint64_t read_ahead::bytes_bound() const { return st_->bound; }

}  // namespace tvvr::io
