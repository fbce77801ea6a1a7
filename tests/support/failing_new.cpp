// The global operator new and delete of the unit tests that link this file (failing_new.hpp):
// malloc and free, or std::bad_alloc on a thread that asked for failures. The over-aligned forms
// stay libstdc++'s (aligned_alloc and free, a pair of their own).
#include "failing_new.hpp"

#include <cstdlib>
#include <new>

namespace tvvr::testing {
thread_local allocation_plan allocations;
}

#ifndef TVVR_UNDER_SHADOW_SANITIZER
namespace {
bool refused() noexcept {
    auto& a = tvvr::testing::allocations;
    if (!a.armed) return false;
    const long n = a.calls++;
    return n >= a.from && n - a.from < a.count;
}
void* allocate(std::size_t n) {
    if (!refused())
        if (void* p = std::malloc(n == 0 ? 1 : n)) return p;
    throw std::bad_alloc();
}
void* allocate(std::size_t n, const std::nothrow_t&) noexcept {
    if (refused()) return nullptr;
    return std::malloc(n == 0 ? 1 : n);
}
}  // namespace

void* operator new(std::size_t n) { return allocate(n); }
void* operator new[](std::size_t n) { return allocate(n); }
void* operator new(std::size_t n, const std::nothrow_t& t) noexcept { return allocate(n, t); }
void* operator new[](std::size_t n, const std::nothrow_t& t) noexcept { return allocate(n, t); }
void operator delete(void* p) noexcept { std::free(p); }
void operator delete[](void* p) noexcept { std::free(p); }
void operator delete(void* p, std::size_t) noexcept { std::free(p); }
void operator delete[](void* p, std::size_t) noexcept { std::free(p); }
void operator delete(void* p, const std::nothrow_t&) noexcept { std::free(p); }
void operator delete[](void* p, const std::nothrow_t&) noexcept { std::free(p); }
#endif
