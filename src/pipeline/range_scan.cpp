// voxel_range(): a step's finite min/max, compiled for every instruction set Highway targets and
// dispatched at run time to the widest the CPU has.
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <limits>
#include <type_traits>

#undef HWY_TARGET_INCLUDE
#define HWY_TARGET_INCLUDE "pipeline/range_scan.cpp"
#include <hwy/foreach_target.h>  // IWYU pragma: keep
#include <hwy/highway.h>

#include "pipeline/range_scan.hpp"

HWY_BEFORE_NAMESPACE();
namespace tvvr::pipeline::HWY_NAMESPACE {
namespace hn = hwy::HWY_NAMESPACE;
namespace {

// Integers: every value counts; a plain loop the compiler vectorises for this copy's target.
template <class T>
bool integer_range(const std::byte* bytes, std::size_t n, double& lo, double& hi) {
    T mn = std::numeric_limits<T>::max(), mx = std::numeric_limits<T>::lowest();
    for (std::size_t i = 0; i < n; ++i) {
        T x;
        std::memcpy(&x, bytes + i * sizeof(T), sizeof(T));
        mn = x < mn ? x : mn;
        mx = x > mx ? x : mx;
    }
    if (n == 0) return false;
    lo = static_cast<double>(mn);
    hi = static_cast<double>(mx);
    return true;
}

// Floats: a lane that is not finite takes +inf into the min and -inf into the max, so it changes
// neither; no finite value at all leaves the min at +inf. Min and Max see no NaN, so their
// results do not depend on the target's NaN rules. Two vectors a turn to hide the latency.
template <class T>
bool float_range(const std::byte* bytes, std::size_t n, double& lo, double& hi) {
    const T inf = std::numeric_limits<T>::infinity();
    T mn = inf, mx = -inf;
    std::size_t i = 0;
    // Vectors load T through a T pointer: only where the bytes are aligned to T (the read
    // buffers and the heap's always are); else the scalar loop does all of it.
    if (reinterpret_cast<std::uintptr_t>(bytes) % alignof(T) == 0) {
        const T* p = reinterpret_cast<const T*>(bytes);
        const hn::ScalableTag<T> d;
        const std::size_t N = hn::Lanes(d);
        const auto pinf = hn::Set(d, inf), ninf = hn::Set(d, -inf);
        auto mn0 = pinf, mn1 = pinf, mx0 = ninf, mx1 = ninf;
        for (; i + 2 * N <= n; i += 2 * N) {
            const auto a = hn::LoadU(d, p + i), b = hn::LoadU(d, p + i + N);
            const auto fa = hn::IsFinite(a), fb = hn::IsFinite(b);
            mn0 = hn::Min(mn0, hn::IfThenElse(fa, a, pinf));
            mx0 = hn::Max(mx0, hn::IfThenElse(fa, a, ninf));
            mn1 = hn::Min(mn1, hn::IfThenElse(fb, b, pinf));
            mx1 = hn::Max(mx1, hn::IfThenElse(fb, b, ninf));
        }
        HWY_ALIGN T lanes[HWY_MAX_BYTES / sizeof(T)];
        hn::Store(hn::Min(mn0, mn1), d, lanes);
        for (std::size_t k = 0; k < N; ++k) mn = std::min(mn, lanes[k]);
        hn::Store(hn::Max(mx0, mx1), d, lanes);
        for (std::size_t k = 0; k < N; ++k) mx = std::max(mx, lanes[k]);
    }
    for (; i < n; ++i) {
        T x;
        std::memcpy(&x, bytes + i * sizeof(T), sizeof(T));
        if (!std::isfinite(x)) continue;
        mn = std::min(mn, x);
        mx = std::max(mx, x);
    }
    if (!(mn <= mx)) return false;
    lo = static_cast<double>(mn);
    hi = static_cast<double>(mx);
    return true;
}

}  // namespace

// False when no voxel is finite (or there are none); else [lo, hi].
bool range_on_target(const std::byte* bytes, std::size_t size, scalar_type type, double& lo, double& hi) {
    return visit_scalar(type, [&](auto x) {
        using T = decltype(x);
        const std::size_t n = size / sizeof(T);
        if constexpr (std::is_floating_point_v<T>) return float_range<T>(bytes, n, lo, hi);
        else return integer_range<T>(bytes, n, lo, hi);
    });
}

}  // namespace tvvr::pipeline::HWY_NAMESPACE
HWY_AFTER_NAMESPACE();

#if HWY_ONCE
namespace tvvr::pipeline {

HWY_EXPORT(range_on_target);

value_range voxel_range(std::span<const std::byte> voxels, scalar_type type) {
    double lo = 0, hi = 1;
    if (!HWY_DYNAMIC_DISPATCH(range_on_target)(voxels.data(), voxels.size(), type, lo, hi)) return {0.0, 1.0};
    return {lo, hi};
}

}  // namespace tvvr::pipeline
#endif
