// Allocation failure injected into a real tvvr process (LD_PRELOAD; tests/app): the calls to
// malloc, calloc, realloc and the aligned allocators numbered [TVVR_FAIL_MALLOC_FROM,
// TVVR_FAIL_MALLOC_FROM + TVVR_FAIL_MALLOC_COUNT) return NULL with ENOMEM, as they do when
// ulimit -v or the machine runs out, at a place the test chooses rather than one the timing of
// malloc's arenas chooses. With TVVR_FAIL_MALLOC_REPORT set, the number of calls is written to
// that file at exit (the test's measure of a run). With TVVR_FAIL_MALLOC_TRACE set, each failing
// call writes its stack to stderr (for a person finding where a failure led; the tests leave it
// off, since the line breaks the one-line rule they check). Nothing is faked but the failure.
#include <execinfo.h>
#include <fcntl.h>
#include <unistd.h>

#include <atomic>
#include <cerrno>
#include <cstddef>
#include <cstdio>
#include <cstdlib>

extern "C" {
void* __libc_malloc(std::size_t) noexcept;
void* __libc_calloc(std::size_t, std::size_t) noexcept;
void* __libc_realloc(void*, std::size_t) noexcept;
void* __libc_memalign(std::size_t, std::size_t) noexcept;
}

namespace {
std::atomic<long> calls{0};
long from = -1, count = 0;
bool ready = false, trace = false;

long number(const char* name, long otherwise) {
    const char* v = std::getenv(name);
    return v ? std::strtol(v, nullptr, 10) : otherwise;
}

[[gnu::constructor(101)]] void init() {
    from = number("TVVR_FAIL_MALLOC_FROM", -1);
    count = number("TVVR_FAIL_MALLOC_COUNT", 0);
    trace = std::getenv("TVVR_FAIL_MALLOC_TRACE") != nullptr;
    if (trace) {  // backtrace() loads libgcc on its first call, which allocates: done here
        void* frames[4];
        (void)backtrace(frames, 4);
    }
    ready = true;
}

[[gnu::destructor]] void report() {
    const char* path = std::getenv("TVVR_FAIL_MALLOC_REPORT");
    if (!path) return;
    const int fd = ::open(path, O_WRONLY | O_CREAT | O_TRUNC, 0644);
    if (fd < 0) return;
    char text[32];
    const int n = std::snprintf(text, sizeof text, "%ld\n", calls.load());
    if (n > 0) (void)!::write(fd, text, static_cast<std::size_t>(n));
    ::close(fd);
}

bool fails() {
    if (!ready) return false;
    const long n = calls.fetch_add(1);
    if (from >= 0 && n >= from && n - from < count) {
        if (trace) {
            void* frames[40];
            const int depth = backtrace(frames, 40);
            char head[64];
            const int len = std::snprintf(head, sizeof head, "fail_malloc: call %ld fails:\n", n);
            if (len > 0) (void)!::write(STDERR_FILENO, head, static_cast<std::size_t>(len));
            backtrace_symbols_fd(frames, depth, STDERR_FILENO);
        }
        errno = ENOMEM;
        return true;
    }
    return false;
}
}  // namespace

extern "C" {
void* malloc(std::size_t n) noexcept { return fails() ? nullptr : __libc_malloc(n); }
void* calloc(std::size_t a, std::size_t b) noexcept { return fails() ? nullptr : __libc_calloc(a, b); }
void* realloc(void* p, std::size_t n) noexcept { return fails() ? nullptr : __libc_realloc(p, n); }
void* memalign(std::size_t a, std::size_t n) noexcept { return fails() ? nullptr : __libc_memalign(a, n); }
void* aligned_alloc(std::size_t a, std::size_t n) noexcept { return fails() ? nullptr : __libc_memalign(a, n); }
int posix_memalign(void** p, std::size_t a, std::size_t n) noexcept {
    if (fails()) return ENOMEM;
    *p = __libc_memalign(a, n);
    return *p ? 0 : ENOMEM;
}
}
