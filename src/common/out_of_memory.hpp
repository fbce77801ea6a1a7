// What a run does when memory runs out where the failure cannot travel back as an error: the
// last net. The large allocations fail as "not enough memory for <what>: N bytes"
// (common/memory.hpp) and stop the run in order; what is left are small allocations in places
// that cannot report them (an Asio initiation, which Asio 1.22 runs inside a noexcept
// await_suspend; a coroutine woken by a mailbox whose wake-up cannot be posted; a stop hook).
// Such a failure loses a suspended coroutine, so the run could neither finish nor stop: the
// process then prints one line naming the memory, removes the temporaries of the files being
// written (frames already written were renamed into place whole and stay), and exits 1.
//
// Three parts, all set up by prepare_for_out_of_memory() at the start of main:
//  - under ulimit -v, glibc's malloc is held to one arena: each extra arena reserves 64 MiB of
//    address space that ulimit -v counts although it is never touched, which made a run's real
//    need 250 MB more than the up-front check counted and depend on thread timing;
//  - a reserve of address space, given back at the first sign of trouble (the run's stop), so
//    that the orderly stop (closing mailboxes, waking coroutines, formatting the error) finds
//    memory;
//  - a std::terminate handler that turns a std::bad_alloc (or a "not enough memory" error) in
//    flight into the one line and exit 1; any other exception keeps the default (abort).
#pragma once

#include <dirent.h>
#include <fcntl.h>
#include <malloc.h>
#include <sys/mman.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <cstddef>
#include <cstdlib>
#include <cstring>
#include <ctime>
#include <exception>
#include <filesystem>
#include <new>
#include <string_view>

#include "common/error.hpp"
#include "common/memory.hpp"

namespace tvvr {

namespace oom_detail {
inline constexpr std::size_t reserve_bytes = 8u << 20;
inline std::atomic<void*> reserve{nullptr};
inline std::atomic<bool> dying{false};
inline std::terminate_handler previous = nullptr;
// Files being written through write_via_temporary: removed by the last net.
inline constexpr int max_temporaries = 64;
inline std::atomic<const char*> temporaries[max_temporaries];
// Directories being written whole (tvvr convert's store): removed by the last net.
inline constexpr int max_temporary_dirs = 4;
inline std::atomic<const char*> temporary_dirs[max_temporary_dirs];
// The name of this thread in the last line ("node 3", "host"); empty for the main thread.
inline thread_local char thread_name[32] = {};
// The program's name at the start of the line ("tvvr", "tvvr-bench").
inline const char* program = "tvvr";
inline std::atomic<bool> prepared{false};
// main printed the run's one line already: the last net then only cleans up and exits.
inline std::atomic<bool> reported{false};
// Threads inside write_via_temporary's write (which creates the temporary), and how many of
// them are this thread: the last net waits for the others before it removes the temporaries.
inline std::atomic<int> writing{0};
inline thread_local int writing_here = 0;

inline void append(char* buf, std::size_t cap, std::size_t& n, const char* s) {
    while (*s && n + 1 < cap) buf[n++] = *s++;
    buf[n] = '\0';
}
}  // namespace oom_detail

// Removes a directory of plain files (a bricked store, complete or not) with system calls only:
// no allocation, async-signal-safe, so it works where memory has run out. std::filesystem's
// remove_all allocates, and under a failed allocation it ends in std::terminate (a noexcept
// frame inside libstdc++), which left a convert's temporary store behind. True when the
// directory is gone (or was never there); a subdirectory inside is left, and so is the directory.
inline bool remove_flat_directory(const char* path) noexcept {
    const int fd = ::open(path, O_RDONLY | O_DIRECTORY | O_CLOEXEC);
    if (fd < 0) return errno == ENOENT;
    alignas(8) char buf[4096];
    // Entries removed while reading may shift the rest: read again from the start until a pass
    // removes nothing (a bounded number of passes).
    for (int pass = 0; pass < 64; ++pass) {
        if (::lseek(fd, 0, SEEK_SET) != 0) break;
        bool removed = false;
        for (;;) {
            const ssize_t n = ::getdents64(fd, buf, sizeof buf);
            if (n <= 0) break;
            for (ssize_t off = 0; off < n;) {
                const auto* e = reinterpret_cast<const struct dirent64*>(buf + off);
                off += e->d_reclen;
                const char* name = e->d_name;
                if (name[0] == '.' && (name[1] == '\0' || (name[1] == '.' && name[2] == '\0'))) continue;
                if (::unlinkat(fd, name, 0) == 0) removed = true;
            }
        }
        if (!removed) break;
    }
    ::close(fd);
    return ::rmdir(path) == 0 || errno == ENOENT;
}

// Gives the reserve back (once; any thread; no allocation).
inline void release_memory_reserve() noexcept {
    if (void* p = oom_detail::reserve.exchange(nullptr)) ::munmap(p, oom_detail::reserve_bytes);
}

// Names the calling thread in the last line: "node 3", "host".
inline void name_this_thread_for_memory_errors(std::string_view name) noexcept {
    const std::size_t n = std::min(name.size(), sizeof oom_detail::thread_name - 1);
    std::memcpy(oom_detail::thread_name, name.data(), n);
    oom_detail::thread_name[n] = '\0';
}

// The last net: one line "<program>: <thread>: <message>" on stderr, the temporaries of files in
// flight removed, exit 1. Only async-signal-safe calls, no allocation; the first thread to get
// here prints and exits, any other waits for the exit.
[[noreturn]] inline void die_of_memory(const char* message) noexcept {
    if (oom_detail::dying.exchange(true))
        for (;;) ::pause();
    // A thread still creating a temporary would create it after the removal below, and the exit
    // would leave it (the likely cause of the one temporary left in 2600 runs of session 11's
    // single-failure sweep at -P 3, lockstep): the net waits for those writes, at most 200 ms. A write that starts from here on parks instead of
    // creating a file (temporary_being_written: dying is set before `writing` is read here, and
    // `writing` before `dying` is read there, so one of the two sees the other).
    timespec start{}, now{};
    ::clock_gettime(CLOCK_MONOTONIC, &start);
    while (oom_detail::writing.load() - oom_detail::writing_here > 0) {
        ::clock_gettime(CLOCK_MONOTONIC, &now);
        if ((now.tv_sec - start.tv_sec) * 1000000000L + (now.tv_nsec - start.tv_nsec) > 200000000L) break;
        const timespec pause{0, 1000000};  // 1 ms
        ::nanosleep(&pause, nullptr);
    }
    // The reserve stays: nothing here allocates, and its munmap (a TLB shoot-down on every core)
    // only lengthened the time in which the other threads still run before the exit.
    for (auto& slot : oom_detail::temporaries)
        if (const char* p = slot.load()) ::unlink(p);
    for (auto& slot : oom_detail::temporary_dirs)
        if (const char* p = slot.load()) (void)remove_flat_directory(p);
    // A second line after main's own (a destructor failing on the way out) would break the
    // one-line rule: main's line stands, the status is the same.
    if (oom_detail::reported.load()) ::_exit(1);
    char line[512];
    std::size_t n = 0;
    line[0] = '\0';
    oom_detail::append(line, sizeof line, n, oom_detail::program);
    oom_detail::append(line, sizeof line, n, ": ");
    if (oom_detail::thread_name[0]) {
        oom_detail::append(line, sizeof line, n, oom_detail::thread_name);
        oom_detail::append(line, sizeof line, n, ": ");
    }
    oom_detail::append(line, sizeof line, n, message);
    if (n + 1 < sizeof line) line[n++] = '\n';
    for (std::size_t done = 0; done < n;) {
        const ssize_t w = ::write(STDERR_FILENO, line + done, n - done);
        if (w <= 0) break;
        done += static_cast<std::size_t>(w);
    }
    ::_exit(1);
}

// The message of the last net for a small allocation that failed while doing `doing`.
#define TVVR_OOM_MESSAGE(doing)                                                                          \
    "not enough memory: a small allocation failed " doing "; lower -P, --image or --readahead, or allow " \
    "more memory"

namespace oom_detail {
// Holds one of `slots` with `path` while it lives (none when all are taken: the last net then
// misses that one); `path` must outlive it.
template <std::size_t N, std::atomic<const char*> (&slots)[N]>
class slot_in_flight {
public:
    explicit slot_in_flight(const std::filesystem::path& path) noexcept {
        for (auto& slot : slots) {
            const char* expected = nullptr;
            if (slot.compare_exchange_strong(expected, path.c_str())) {
                slot_ = &slot;
                return;
            }
        }
    }
    ~slot_in_flight() {
        if (slot_) slot_->store(nullptr);
    }
    slot_in_flight(const slot_in_flight&) = delete;
    slot_in_flight& operator=(const slot_in_flight&) = delete;

private:
    std::atomic<const char*>* slot_ = nullptr;
};
}  // namespace oom_detail

// Marks `path` (a temporary being written) for removal by the last net while it lives.
using temporary_in_flight = oom_detail::slot_in_flight<oom_detail::max_temporaries, oom_detail::temporaries>;

// While it lives, this thread may create the temporary that a temporary_in_flight names: the
// last net waits for it before removing the temporaries. Made once the last net has begun, it
// parks the thread until the exit instead, so that no temporary appears after the removal.
class temporary_being_written {
public:
    temporary_being_written() noexcept {
        oom_detail::writing.fetch_add(1);
        ++oom_detail::writing_here;
        if (oom_detail::dying.load()) {
            --oom_detail::writing_here;
            oom_detail::writing.fetch_sub(1);
            for (;;) ::pause();
        }
    }
    ~temporary_being_written() {
        --oom_detail::writing_here;
        oom_detail::writing.fetch_sub(1);
    }
    temporary_being_written(const temporary_being_written&) = delete;
    temporary_being_written& operator=(const temporary_being_written&) = delete;
};
// Marks `path` (a directory of plain files being written whole, such as tvvr convert's store)
// for removal by the last net while it lives.
using temporary_directory_in_flight = oom_detail::slot_in_flight<oom_detail::max_temporary_dirs, oom_detail::temporary_dirs>;

namespace oom_detail {
[[noreturn]] inline void on_terminate() noexcept {
    if (const std::exception_ptr e = std::current_exception()) {
        try {
            std::rethrow_exception(e);
        } catch (const std::bad_alloc&) {
            die_of_memory(TVVR_OOM_MESSAGE("where it could not be reported"));
        } catch (const tvvr::error& x) {
            if (std::strncmp(x.what(), "not enough memory", 17) == 0) die_of_memory(x.what());
        } catch (...) {
        }
    }
    if (previous) previous();
    std::abort();
}
}  // namespace oom_detail

// main printed the one line of its error: a later last net prints nothing more.
inline void note_error_reported() noexcept { oom_detail::reported.store(true); }

// Call before any thread starts: from a constructor that runs before the program's static
// initialisers (CLI11's global validators allocate), and again in main (once is enough).
inline void prepare_for_out_of_memory(const char* program) noexcept {
    if (oom_detail::prepared.exchange(true)) return;
    oom_detail::program = program;
    if (address_space_limited()) (void)::mallopt(M_ARENA_MAX, 1);
    void* p = ::mmap(nullptr, oom_detail::reserve_bytes, PROT_NONE, MAP_PRIVATE | MAP_ANONYMOUS | MAP_NORESERVE, -1, 0);
    if (p != MAP_FAILED) oom_detail::reserve.store(p);
    oom_detail::previous = std::set_terminate(oom_detail::on_terminate);
}

}  // namespace tvvr
