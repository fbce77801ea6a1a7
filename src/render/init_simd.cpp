// The init stage's gradient rows in SIMD (central differences converted to half floats), with
// runtime dispatch to the widest instruction set the CPU has (Highway).
#include <cstddef>
#include <cstdint>
#include <cstring>
#include <algorithm>
#include <vector>

#undef HWY_TARGET_INCLUDE
#define HWY_TARGET_INCLUDE "render/init_simd.cpp"
#include <hwy/foreach_target.h>  // IWYU pragma: keep
#include <hwy/highway.h>

#include "render/brick.hpp"
#include "render/init_simd.hpp"

HWY_BEFORE_NAMESPACE();
namespace tvvr::render::detail::HWY_NAMESPACE {
namespace hn = hwy::HWY_NAMESPACE;

namespace {

// Central differences of lanes x..x+N-1 of a row and their values as two 32-bit words per voxel:
// (gx | gy << 16) and (gz | code << 16), gradients in half-float bits, the layout of brick::voxels. Every voxel, in a vector or in the
// one-lane tail, goes through the same conversion, so a voxel's gradient has the same bits
// whichever brick computes it.
template <class D>
void row_part(D d, const gradient_row& a, std::int64_t x, float xinv, std::int64_t xm, std::int64_t xp) {
    const hn::RebindToUnsigned<D> du;
    const hn::Rebind<hwy::float16_t, D> dh;
    const hn::Rebind<std::uint16_t, D> du16;
    auto bits = [&](hn::Vec<D> v) { return hn::PromoteTo(du, hn::BitCast(du16, hn::DemoteTo(dh, v))); };
    const auto gx = hn::Mul(hn::Sub(hn::LoadU(d, a.r + xp), hn::LoadU(d, a.r + xm)), hn::Set(d, xinv));
    const auto gy = hn::Mul(hn::Sub(hn::LoadU(d, a.ryp + x), hn::LoadU(d, a.rym + x)), hn::Set(d, a.yinv));
    const auto gz = hn::Mul(hn::Sub(hn::LoadU(d, a.rzp + x), hn::LoadU(d, a.rzm + x)), hn::Set(d, a.zinv));
    const auto w0 = hn::Or(bits(gx), hn::ShiftLeft<16>(bits(gy)));
    // The value code: round(v * 2^15), exact to decode; NaN (a non-finite voxel) gets nan_code.
    const auto v = hn::LoadU(d, a.r + x);
    const auto q = hn::BitCast(du, hn::NearestInt(hn::Mul(v, hn::Set(d, brick::value_scale))));
    const auto code = hn::IfThenElse(hn::RebindMask(du, hn::Eq(v, v)), q, hn::Set(du, brick::nan_code));
    const auto w1 = hn::Or(bits(gz), hn::ShiftLeft<16>(code));
    HWY_ALIGN std::uint32_t t0[HWY_MAX_BYTES / 4], t1[HWY_MAX_BYTES / 4];
    hn::Store(w0, du, t0);
    hn::Store(w1, du, t1);
    std::uint32_t* out = a.out + 2 * x;  // linear (gradients_of_row copies blocked rows in place)
    for (std::size_t j = 0; j < hn::Lanes(d); ++j) {
        out[2 * j] = t0[j];
        out[2 * j + 1] = t1[j];
    }
}

}  // namespace

void gradients_of_row(const gradient_row& blocked_or_linear) {
    // Blocked order: the row in linear order into a scratch row, then each run of 8 voxels (64
    // bytes, one cache line) to its block; per-voxel scattered stores cost 1 ms more for 128^3.
    gradient_row a = blocked_or_linear;
    const bool blocked = a.x_shift != 0;
    if (blocked) a.out = a.scratch;
    const hn::ScalableTag<float> d;
    const hn::CappedTag<float, 1> d1;
    const auto n = static_cast<std::int64_t>(hn::Lanes(d));
    const std::int64_t sx = a.sx;
    // The interior: x - 1 and x + 1 exist, distance 2.
    std::int64_t x = 1;
    for (; x + n <= sx - 1; x += n) row_part(d, a, x, 0.5f, x - 1, x + 1);
    // The rest of the interior as one vector ending at sx - 2, over voxels already done (the same
    // bits again: each lane is the same arithmetic) where the row has a vector's worth; one lane
    // at a time was a fifth of this function's time at 128^3 (14 of 126 interior voxels a row).
    if (x < sx - 1 && sx - 1 - n >= 1) row_part(d, a, sx - 1 - n, 0.5f, sx - 2 - n, sx - n);
    else
        for (; x < sx - 1; ++x) row_part(d1, a, x, 0.5f, x - 1, x + 1);
    // The ends, with their clamped neighbours (a.x_lo, a.x_hi).
    row_part(d1, a, 0, a.x_lo.inv, a.x_lo.minus, a.x_lo.plus);
    if (sx > 1) row_part(d1, a, sx - 1, a.x_hi.inv, a.x_hi.minus, a.x_hi.plus);
    if (blocked) {
        const gradient_row& b = blocked_or_linear;  // x_part(x) = (x >> 3) * x_outer + (x & 7)
        for (std::int64_t x0 = 0; x0 < sx; x0 += 8)
            std::memcpy(b.out + 2 * ((x0 >> b.x_shift) * b.x_outer), b.scratch + 2 * x0,
                        static_cast<std::size_t>(std::min<std::int64_t>(8, sx - x0)) * 2 * sizeof(std::uint32_t));
    }
}

}  // namespace tvvr::render::detail::HWY_NAMESPACE
HWY_AFTER_NAMESPACE();

#if HWY_ONCE
namespace tvvr::render::detail {
HWY_EXPORT(gradients_of_row);
void dispatch_gradients_of_row(const gradient_row& a) { HWY_DYNAMIC_DISPATCH(gradients_of_row)(a); }
}  // namespace tvvr::render::detail
#endif
