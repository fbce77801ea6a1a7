// The SIMD kernel's stream of rays: a row's pixels set up in double lanes (setup_rays), bit for bit
// the scalar loop's setup_ray, and handed out one owned run at a time (ray_stream).
// Included once per Highway target by raycast_simd.cpp.
#if defined(TVVR_RENDER_RAYCAST_RAYS_INL_H_) == defined(HWY_TARGET_TOGGLE)
#ifdef TVVR_RENDER_RAYCAST_RAYS_INL_H_
#undef TVVR_RENDER_RAYCAST_RAYS_INL_H_
#else
#define TVVR_RENDER_RAYCAST_RAYS_INL_H_
#endif

#include <algorithm>
#include <cstddef>
#include <cstdint>
#include <cstring>

#include "render/raycast_scalar-inl.hpp"
#include <hwy/highway.h>

HWY_BEFORE_NAMESPACE();
namespace tvvr::render::detail::HWY_NAMESPACE {
namespace hn = hwy::HWY_NAMESPACE;

constexpr std::size_t max_dlanes = HWY_MAX_BYTES / sizeof(double);

// The lanes of mask `m` as bits, lane j at bit j (for visiting the set lanes with ctz), and the
// bits of every lane of `d`: a vector has at most 64 lanes here (512 bits of bytes).
template <class D>
HWY_INLINE std::uint64_t lane_bits(D d, hn::Mask<D> m) {
    std::uint8_t bytes[8] = {};
    hn::StoreMaskBits(d, m, bytes);
    std::uint64_t b;
    std::memcpy(&b, bytes, sizeof b);
    const std::size_t n = hn::Lanes(d);
    return n < 64 ? b & ((std::uint64_t{1} << n) - 1) : b;
}
template <class D>
HWY_INLINE std::uint64_t all_lane_bits(D d) {
    const std::size_t n = hn::Lanes(d);
    return n < 64 ? (std::uint64_t{1} << n) - 1 : ~std::uint64_t{0};
}

// Float to int32 by truncation, for values known to be in int32's range (clamped positions, the
// clamped table coordinate, a cell's last sample bounded by the ray's): the bare conversion,
// without the fix-up for out-of-range lanes that Highway 1.0's ConvertTo adds on x86 (three more
// operations a conversion, on the march's chain). A lane whose value is not finite (an idle lane's
// unset state) gets some integer, which the caller masks off.
template <class DI, class VF>
HWY_INLINE hn::Vec<DI> trunc_in_range(DI di, VF v) {
#if HWY_ARCH_X86 && HWY_TARGET != HWY_EMU128 && HWY_TARGET != HWY_SCALAR
    (void)di;
    if constexpr (sizeof(v.raw) == 64) {
        return hn::Vec<DI>{_mm512_cvttps_epi32(v.raw)};
    } else if constexpr (sizeof(v.raw) == 32) {
        return hn::Vec<DI>{_mm256_cvttps_epi32(v.raw)};
    } else {
        return hn::Vec<DI>{_mm_cvttps_epi32(v.raw)};
    }
#else
    return hn::ConvertTo(di, v);
#endif
}

// The set-up of pixels px0 .. px0 + n - 1 of row py (n at most the double lanes), in double lanes:
// setup_ray's arithmetic operation by operation (camera::ray_through, the two slab tests, the
// jitter, the whole-volume and owned runs; IEEE division, square root, floor and ceil give the same
// bits in a lane as in a scalar, and neither side fuses), then trim_run's result (below). Returns
// the lanes j whose pixel px0 + j has owned samples (bit j), each with its run in runs[j]. A fifth
// of the kernel's time was the scalar set-up of one ray after another.
inline std::uint64_t setup_rays(const cast_setup& cs, int px0, int py, int n, ray_run* runs) {
    const hn::ScalableTag<double> dd;
    using VD = hn::Vec<decltype(dd)>;
    const hn::Rebind<std::int32_t, decltype(dd)> di32;
    const hn::Rebind<std::uint32_t, decltype(dd)> du32;
    const std::size_t M = hn::Lanes(dd);
    const camera& cam = *cs.cam;
    HWY_ALIGN double fxs[max_dlanes];
    HWY_ALIGN std::int32_t pxs[max_dlanes];
    for (std::size_t j = 0; j < M; ++j) {
        pxs[j] = px0 + std::min(static_cast<int>(j), n - 1);
        fxs[j] = pxs[j] + 0.5;
    }
    const VD fx = hn::Load(dd, fxs), fy = hn::Set(dd, py + 0.5);
    VD o[3], d[3];
    {
        VD off[3];
        for (int a = 0; a < 3; ++a)
            off[a] = hn::Add(hn::Add(hn::Set(dd, cam.corner[a]), hn::Mul(fx, hn::Set(dd, cam.pixel_dx[a]))),
                             hn::Mul(fy, hn::Set(dd, cam.pixel_dy[a])));
        if (cam.ortho) {
            for (int a = 0; a < 3; ++a) {
                o[a] = off[a];
                d[a] = hn::Set(dd, cam.forward[a]);
            }
        } else {
            const VD len2 = hn::Add(hn::Add(hn::Mul(off[0], off[0]), hn::Mul(off[1], off[1])), hn::Mul(off[2], off[2]));
            const VD inv = hn::Div(hn::Set(dd, 1.0), hn::Sqrt(len2));
            for (int a = 0; a < 3; ++a) {
                o[a] = hn::Set(dd, cam.eye[a]);
                d[a] = hn::Mul(inv, off[a]);
            }
        }
    }
    const VD zero = hn::Zero(dd);
    // slab(): std::max(a, b) is a < b ? b : a, std::min(a, b) is b < a ? b : a.
    auto slab_v = [&](const vec3& lo, const vec3& hi, VD& enter, VD& exit) {
        enter = hn::Set(dd, -inf);
        exit = hn::Set(dd, inf);
        auto empty = hn::Lt(zero, zero);
        for (int a = 0; a < 3; ++a) {
            const VD l = hn::Set(dd, lo[a]), h = hn::Set(dd, hi[a]);
            const auto parallel = hn::Eq(d[a], zero);
            empty = hn::Or(empty, hn::And(parallel, hn::Or(hn::Lt(o[a], l), hn::Gt(o[a], h))));
            const VD t1 = hn::Div(hn::Sub(l, o[a]), d[a]), t2 = hn::Div(hn::Sub(h, o[a]), d[a]);
            const auto swap = hn::Gt(t1, t2);
            const VD near = hn::IfThenElse(swap, t2, t1), far = hn::IfThenElse(swap, t1, t2);
            enter = hn::IfThenElse(parallel, enter, hn::IfThenElse(hn::Lt(enter, near), near, enter));
            exit = hn::IfThenElse(parallel, exit, hn::IfThenElse(hn::Lt(far, exit), far, exit));
        }
        return hn::AndNot(empty, hn::Le(enter, exit));
    };
    VD we, wx, me, mx;
    auto hit = slab_v(cs.whole_lo, cs.whole_hi, we, wx);
    if (!cam.ortho) we = hn::IfThenElse(hn::Lt(we, zero), zero, we);
    hit = hn::And(hit, hn::Le(we, wx));
    // Most of an image's pixels miss the volume, and they come in runs: a batch of which no ray
    // meets the volume ends here, before the brick's slab and the run's divisions.
    if (hn::AllFalse(dd, hit)) return 0;
    hit = hn::And(hit, slab_v(cs.box_lo, cs.box_hi, me, mx));
    if (hn::AllFalse(dd, hit)) return 0;
    const VD step = hn::Set(dd, cs.step);
    VD jit = zero;
    if (cs.jitter) {
        // pixel_jitter (lowbias32 of the pixel) in 32-bit lanes: the top 24 bits as a fraction.
        auto h = hn::Xor(hn::Mul(hn::BitCast(du32, hn::Load(di32, pxs)), hn::Set(du32, 0x9E3779B1u)),
                         hn::Set(du32, static_cast<std::uint32_t>(py) * 0x85EBCA77u));
        h = hn::Xor(h, hn::ShiftRight<16>(h));
        h = hn::Mul(h, hn::Set(du32, 0x7feb352du));
        h = hn::Xor(h, hn::ShiftRight<15>(h));
        h = hn::Mul(h, hn::Set(du32, 0x846ca68bu));
        h = hn::Xor(h, hn::ShiftRight<16>(h));
        const VD frac = hn::Mul(hn::PromoteTo(dd, hn::BitCast(di32, hn::ShiftRight<8>(h))), hn::Set(dd, 1.0 / 16777216.0));
        const VD len = hn::Sub(wx, we);
        jit = hn::Mul(frac, hn::IfThenElse(hn::Lt(len, step), len, step));
    }
    const VD t0 = hn::Add(we, jit);
    const VD span = hn::Floor(hn::Div(hn::Sub(wx, t0), step));
    hit = hn::AndNot(hn::Lt(span, zero), hit);
    const VD cap = hn::Set(dd, 2.0e9);
    const VD last = hn::IfThenElse(hn::Lt(cap, span), cap, span);
    // std::clamp(v, 0, last): v < 0 ? 0 : last < v ? last : v (the values are integers).
    auto clamp0 = [&](VD v) { return hn::IfThenElse(hn::Lt(v, zero), zero, hn::IfThenElse(hn::Lt(last, v), last, v)); };
    const VD ka = clamp0(hn::Sub(hn::Ceil(hn::Div(hn::Sub(me, t0), step)), hn::Set(dd, 1.0)));
    const VD kb = clamp0(hn::Add(hn::Floor(hn::Div(hn::Sub(mx, t0), step)), hn::Set(dd, 1.0)));
    // The run's fields in float (the conversions of ray_run{float(...)}), and trim_run's first
    // tests in lanes: a ray whose samples ka and kb are both owned (nearly every ray) keeps them,
    // and only the others take trim_run's loops. at(k) is madd(float(k), dt, t0), then
    // madd(t, d, o): MulAdd is madd on every target (one rounding where the target fuses).
    const hn::Rebind<float, decltype(dd)> dfh;
    const auto dt = hn::Set(dfh, static_cast<float>(cs.step)), t0f = hn::DemoteTo(dfh, t0);
    hn::Vec<decltype(dfh)> of[3], df3[3];
    for (int a = 0; a < 3; ++a) {
        of[a] = hn::DemoteTo(dfh, o[a]);
        df3[a] = hn::DemoteTo(dfh, d[a]);
    }
    auto owned_at = [&](VD k) {
        const auto t = hn::MulAdd(hn::DemoteTo(dfh, k), dt, t0f);
        auto in = hn::Le(t, t);  // (every lane with a number; any other takes trim_run)
        for (int a = 0; a < 3; ++a) {
            const auto p = hn::MulAdd(t, df3[a], of[a]);
            in = hn::And(in, hn::And(hn::Ge(p, hn::Set(dfh, cs.own_lo[a])), hn::Lt(p, hn::Set(dfh, cs.own_hi[a]))));
        }
        return in;
    };
    const std::uint64_t kept = lane_bits(dd, hn::Le(ka, kb)) & lane_bits(dfh, hn::And(owned_at(ka), owned_at(kb)));
    HWY_ALIGN float so[3][max_dlanes], sd[3][max_dlanes], st0[max_dlanes];
    HWY_ALIGN std::int32_t ska[max_dlanes], skb[max_dlanes], slast[max_dlanes];
    for (int a = 0; a < 3; ++a) {
        hn::Store(of[a], dfh, so[a]);
        hn::Store(df3[a], dfh, sd[a]);
    }
    hn::Store(t0f, dfh, st0);
    // (ka, kb and last are integers in [0, 2e9]: exact in int32)
    hn::Store(hn::DemoteTo(di32, hn::IfThenElseZero(hit, ka)), di32, ska);
    hn::Store(hn::DemoteTo(di32, hn::IfThenElseZero(hit, kb)), di32, skb);
    hn::Store(hn::DemoteTo(di32, hn::IfThenElseZero(hit, last)), di32, slast);
    // (lanes from n on repeat pixel n - 1: not theirs)
    const std::uint64_t mine = (std::uint64_t{1} << n) - 1, m_hit = lane_bits(dd, hit) & mine;
    std::uint64_t ok = m_hit & kept;
    for (std::uint64_t m = m_hit; m != 0; m &= m - 1) {
        const auto j = static_cast<std::size_t>(__builtin_ctzll(m));
        ray_run& r = runs[j];
        r = ray_run{{so[0][j], so[1][j], so[2][j]}, {sd[0][j], sd[1][j], sd[2][j]}, st0[j], static_cast<float>(cs.step), ska[j], skb[j], slast[j]};
        if (!(ok >> j & 1) && trim_run(cs, r, ska[j], skb[j], slast[j])) ok |= std::uint64_t{1} << j;
    }
    return ok;
}

// The rays of the image rectangle in row order, set up a row's double lanes at a time
// (setup_rays); the stop flag is looked at once per row. With check_setup, every ray is also set
// up by setup_ray, the scalar code, and a ray whose run differs in any bit is counted.
struct ray_stream {
    const cast_setup& cs;
    int px, py;
    bool stopped = false;
    std::uint64_t mismatches = 0;
    ray_run runs[max_dlanes];
    std::uint64_t ok = 0;  // the batch's lanes not yet handed out that have owned samples
    int first_pixel = 0;   // the batch's first pixel index
    explicit ray_stream(const cast_setup& c) : cs(c), px(c.r.x0), py(c.r.y0) {}
    // The next ray with owned samples and its pixel index; false when none is left. Visits the
    // batch's bits: the branch on each lane's flag that this replaces held a third of the
    // function's perf samples (session 12).
    bool next(ray_run& s, std::int32_t& pixel) {
        for (;;) {
            if (ok != 0) {
                const int j = __builtin_ctzll(ok);
                ok &= ok - 1;
                s = runs[j];
                pixel = first_pixel + j;
                return true;
            }
            if (py >= cs.r.y1) return false;
            if (px == cs.r.x0 && stop_requested(cs)) {
                stopped = true;
                py = cs.r.y1;
                return false;
            }
            const int n = std::min(static_cast<int>(hn::Lanes(hn::ScalableTag<double>())), cs.r.x1 - px);
            ok = setup_rays(cs, px, py, n, runs);
            if (cs.check_setup) check(px, py, n);
            first_pixel = py * cs.cam->width + px;
            px += n;
            if (px == cs.r.x1) {
                px = cs.r.x0;
                ++py;
            }
        }
    }

private:
    void check(int x0, int y, int n) {
        for (int j = 0; j < n; ++j) {
            ray_run r{};
            const bool want = setup_ray(cs, x0 + j, y, r);
            if (want != ((ok >> j & 1) != 0)) {
                ++mismatches;
                continue;
            }
            if (!want) continue;
            const ray_run& g = runs[j];
            bool same = g.ka == r.ka && g.kb == r.kb && g.last == r.last && std::memcmp(&g.t0, &r.t0, sizeof r.t0) == 0;
            for (int a = 0; a < 3; ++a)
                same = same && std::memcmp(&g.o[a], &r.o[a], sizeof(float)) == 0 && std::memcmp(&g.d[a], &r.d[a], sizeof(float)) == 0;
            if (!same) ++mismatches;
        }
    }
};

}  // namespace tvvr::render::detail::HWY_NAMESPACE
HWY_AFTER_NAMESPACE();

#endif  // include guard
