// blend_voxels(): a frame between two steps, voxel by voxel. The loop is compiled for every
// instruction set Highway targets and the widest the CPU has is chosen at run time: the build's
// baseline (x86-64, SSE2) holds 2 doubles a vector, AVX2 4, AVX-512 8.
#include <cassert>
#include <cstddef>
#include <cstring>
#include <span>

#undef HWY_TARGET_INCLUDE
#define HWY_TARGET_INCLUDE "pipeline/blend.cpp"
#include <hwy/foreach_target.h>  // IWYU pragma: keep
#include <hwy/highway.h>

#include "pipeline/timeline.hpp"

HWY_BEFORE_NAMESPACE();
namespace tvvr::pipeline::HWY_NAMESPACE {
namespace {

// out[i] = a[i] + w (b[i] - a[i]) in double, stored as Out. A plain loop the compiler vectorises
// for the target this copy is built for (loads through memcpy: the spans hold bytes). No FMA
// contraction, so every target rounds alike and a frame's bits do not depend on the CPU.
template <class T, class Out>
void blend_typed(const std::byte* a, const std::byte* b, std::size_t n, double w, std::byte* out) {
#if defined(__clang__)
#pragma clang fp contract(off)
#endif
    for (std::size_t i = 0; i < n; ++i) {
        T x, y;
        std::memcpy(&x, a + i * sizeof(T), sizeof(T));
        std::memcpy(&y, b + i * sizeof(T), sizeof(T));
        const double dx = static_cast<double>(x);
        const Out v = static_cast<Out>(dx + w * (static_cast<double>(y) - dx));
        std::memcpy(out + i * sizeof(Out), &v, sizeof(Out));
    }
}

}  // namespace

void blend_on_target(const std::byte* a, const std::byte* b, std::size_t n, scalar_type t, double w, std::byte* out) {
    visit_scalar(t, [&](auto x) {
        using T = decltype(x);
        if (blend_type(t) == scalar_type::f32) blend_typed<T, float>(a, b, n, w, out);
        else blend_typed<T, double>(a, b, n, w, out);
    });
}

}  // namespace tvvr::pipeline::HWY_NAMESPACE
HWY_AFTER_NAMESPACE();

#if HWY_ONCE
namespace tvvr::pipeline {

HWY_EXPORT(blend_on_target);

void blend_voxels(std::span<const std::byte> a, std::span<const std::byte> b, scalar_type t, float weight,
                  std::span<std::byte> out) {
    assert(a.size() == b.size() && a.size() / scalar_size(t) * scalar_size(blend_type(t)) == out.size());
    HWY_DYNAMIC_DISPATCH(blend_on_target)(a.data(), b.data(), a.size() / scalar_size(t), t, weight, out.data());
}

}  // namespace tvvr::pipeline
#endif
