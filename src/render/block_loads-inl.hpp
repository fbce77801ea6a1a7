// How the SIMD kernel (raycast_simd.cpp) reads voxel words and table entries: 64-bit gathers,
// half floats to floats, and per-lane 16-byte loads combined into vectors and transposed inside
// 128-bit blocks where they beat gathers.
// Included once per Highway target by raycast_simd.cpp.
#if defined(TVVR_RENDER_BLOCK_LOADS_INL_H_) == defined(HWY_TARGET_TOGGLE)
#ifdef TVVR_RENDER_BLOCK_LOADS_INL_H_
#undef TVVR_RENDER_BLOCK_LOADS_INL_H_
#else
#define TVVR_RENDER_BLOCK_LOADS_INL_H_
#endif

#include <cstddef>
#include <cstdint>
#include <hwy/highway.h>

HWY_BEFORE_NAMESPACE();
namespace tvvr::render::detail::HWY_NAMESPACE {
namespace hn = hwy::HWY_NAMESPACE;

// One 64-bit word per lane at base[idx] (two gathers of N/2 64-bit lanes), as its low and high
// 32-bit halves in lane order: half the gather instructions of two 32-bit gathers at AVX3,
// and half the elements.
template <class DI>
HWY_INLINE void gather64(DI di, const std::int64_t* base, hn::Vec<DI> idx, hn::Vec<DI>& low, hn::Vec<DI>& high) {
    const hn::Repartition<std::int64_t, DI> d64;
    const hn::Half<DI> dih;
    const auto g0 = hn::BitCast(di, hn::GatherIndex(d64, base, hn::PromoteTo(d64, hn::LowerHalf(dih, idx))));
    const auto g1 = hn::BitCast(di, hn::GatherIndex(d64, base, hn::PromoteTo(d64, hn::UpperHalf(dih, idx))));
    low = hn::ConcatEven(di, g1, g0);
    high = hn::ConcatOdd(di, g1, g0);
}

// Half floats to floats, from the low or high 16 bits of each 32-bit lane of w.
template <class DF, class V>
HWY_INLINE hn::Vec<DF> half_lo(DF df, V w) {
    const hn::RebindToUnsigned<DF> du;
    const hn::Rebind<std::uint16_t, DF> du16;
    const hn::Rebind<hwy::float16_t, DF> df16;
    return hn::PromoteTo(df, hn::BitCast(df16, hn::TruncateTo(du16, hn::BitCast(du, w))));
}
template <class DF, class V>
HWY_INLINE hn::Vec<DF> half_hi(DF df, V w) {
    const hn::RebindToUnsigned<DF> du;
    return half_lo(df, hn::ShiftRight<16>(hn::BitCast(du, w)));
}

// Block loads instead of gathers. A gather's cost is per element (session 4's Intel VM and session
// 5's Zen 4 VM alike, docs/rendering.md): on the Zen 4 one, 16 eight-lane 64-bit gathers cost about
// five times what the same 128 words cost as 64 unaligned 128-bit loads combined into vectors. What a lane needs comes in adjacent
// pairs: a sample's corners x and x + 1 of one (y, z) row are neighbouring voxel words, and the
// table entries li and li + 1 are neighbouring RGBA floats. So each lane loads 16 bytes per pair,
// and a 4 x 4 transpose inside 128-bit blocks turns them into lane-order vectors.
//
// load_lanes(d, p, off, q): the vector whose 128-bit block b is the 16 bytes at p[4 b + q] + off,
// i.e. the blocks of lanes q, 4 + q, 8 + q, ... (so that the transpose below returns lanes in order).
#if !HWY_HAVE_SCALABLE
constexpr bool block_loads = hn::MaxLanes(hn::ScalableTag<float>()) >= 4;
template <class D, class T>
HWY_INLINE hn::Vec<D> load_lanes(D d, const T* const* p, std::ptrdiff_t off, std::size_t q, std::size_t b0 = 0) {
    if constexpr (hn::MaxLanes(D()) <= 16 / sizeof(hn::TFromD<D>)) {
        return hn::LoadU(d, reinterpret_cast<const hn::TFromD<D>*>(p[4 * b0 + q] + off));
    } else {
        const hn::Half<D> dh;
        constexpr std::size_t half_blocks = hn::MaxLanes(D()) * sizeof(hn::TFromD<D>) / 32;
        return hn::Combine(d, load_lanes(dh, p, off, q, b0 + half_blocks), load_lanes(dh, p, off, q, b0));
    }
}
// The 4 x 4 transpose of 32-bit elements inside each 128-bit block of v0..v3: out e, lane 4 b + i
// = element e of block b of v i.
template <class D>
HWY_INLINE void transpose_blocks(D d, hn::Vec<D> v0, hn::Vec<D> v1, hn::Vec<D> v2, hn::Vec<D> v3, hn::Vec<D> out[4]) {
    const hn::Repartition<std::uint64_t, D> d64;
    const auto t0 = hn::BitCast(d64, hn::InterleaveLower(d, v0, v1)), t1 = hn::BitCast(d64, hn::InterleaveLower(d, v2, v3));
    const auto t2 = hn::BitCast(d64, hn::InterleaveUpper(d, v0, v1)), t3 = hn::BitCast(d64, hn::InterleaveUpper(d, v2, v3));
    out[0] = hn::BitCast(d, hn::InterleaveLower(d64, t0, t1));
    out[1] = hn::BitCast(d, hn::InterleaveUpper(d64, t0, t1));
    out[2] = hn::BitCast(d, hn::InterleaveLower(d64, t2, t3));
    out[3] = hn::BitCast(d, hn::InterleaveUpper(d64, t2, t3));
}
// The 16 bytes at p[j] + off for every lane j, transposed: out e holds 32-bit element e of each lane's.
template <class D, class T>
HWY_INLINE void load_transposed(D d, const T* const* p, std::ptrdiff_t off, hn::Vec<D> out[4]) {
    transpose_blocks(d, load_lanes(d, p, off, 0), load_lanes(d, p, off, 1), load_lanes(d, p, off, 2), load_lanes(d, p, off, 3), out);
}
#else
constexpr bool block_loads = false;
#endif

}  // namespace tvvr::render::detail::HWY_NAMESPACE
HWY_AFTER_NAMESPACE();

#endif  // include guard
