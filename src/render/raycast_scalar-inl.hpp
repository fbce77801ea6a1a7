// The per-target part every kernel shares (a ray's sample run and ownership), and the scalar
// reference loop: one ray at a time, the implementation the SIMD kernel is tested against.
// Included once per Highway target by raycast_simd.cpp, so that the reference is compiled for the
// same instruction set it is compared with (FMA, F16C) and a benchmark of scalar against SIMD at
// one target compares loops, not compiler flags.
#if defined(TVVR_RENDER_RAYCAST_SCALAR_INL_H_) == defined(HWY_TARGET_TOGGLE)
#ifdef TVVR_RENDER_RAYCAST_SCALAR_INL_H_
#undef TVVR_RENDER_RAYCAST_SCALAR_INL_H_
#else
#define TVVR_RENDER_RAYCAST_SCALAR_INL_H_
#endif

#include <hwy/highway.h>

#include "render/raycast_setup.hpp"

HWY_BEFORE_NAMESPACE();
namespace tvvr::render::detail::HWY_NAMESPACE {
namespace hn = hwy::HWY_NAMESPACE;

// a * b + c exactly as the SIMD kernel's hn::MulAdd computes it on this target: fused where the
// target has FMA (AVX2, AVX3: the same bits as std::fma), a product and then a sum where it has
// not (SSE4, SSSE3, EMU128). Sample positions go through it in every kernel, so the scalar loop
// and the SIMD kernel put every sample at the same float position on every target. (Until session
// 9 the scalar loop called std::fma, which on a target without FMA is libm's exact fmaf: positions
// one rounding apart from the SIMD kernel's, a frame difference of up to 1.4e-5 on long rays.)
// (Through a one-lane hn::MulAdd the scalar loop was 4 % slower at AVX3: the lane moves cost.)
HWY_INLINE float madd(float a, float b, float c) {
#if HWY_NATIVE_FMA
    return std::fma(a, b, c);
#else
#pragma clang fp contract(off)
    return a * b + c;
#endif
}

// One ray's run of owned samples k = ka..kb, at t_k = madd(k, dt, t0), p = madd(t_k, d, o); `last`
// is the ray's last sample in the whole volume (pre-integrated segments end there).
struct ray_run {
    float o[3], d[3], t0, dt;
    std::int32_t ka, kb;
    std::int32_t last = 0;
    void at(std::int64_t k, float p[3]) const {
        const float t = madd(static_cast<float>(k), dt, t0);
        for (int a = 0; a < 3; ++a) p[a] = madd(t, d[a], o[a]);
    }
};

// The owned run of a ray whose whole-volume run is samples 0..last, from the slab estimate
// ka..kb (widened by one step): positions are monotone in k, so the exact ownership test trims
// samples another brick owns off both ends. False when none is left. Forced inline: called once
// a ray from setup_rays' loop, out of line it cost the SIMD ray cast 2.7 % (session 9).
HWY_INLINE bool trim_run(const cast_setup& cs, ray_run& s, std::int64_t ka, std::int64_t kb, std::int64_t last) {
    auto owned = [&](const float p[3]) {
        return p[0] >= cs.own_lo[0] && p[0] < cs.own_hi[0] && p[1] >= cs.own_lo[1] && p[1] < cs.own_hi[1] &&
               p[2] >= cs.own_lo[2] && p[2] < cs.own_hi[2];
    };
    float p[3];
    while (ka <= kb && (s.at(ka, p), !owned(p))) ++ka;
    while (kb >= ka && (s.at(kb, p), !owned(p))) --kb;
    if (ka > kb) return false;
    s.ka = static_cast<std::int32_t>(ka);
    s.kb = static_cast<std::int32_t>(kb);
    s.last = static_cast<std::int32_t>(last);
    return true;
}

// The samples of pixel (px, py)'s ray that this brick owns; false when there are none. Every
// kernel and every brick runs this arithmetic (the SIMD kernel sets up a row's rays in double
// lanes with the same operations: setup_rays in raycast_simd.cpp, tested bit for bit), so they
// agree on which brick takes which sample. No operation here may be fused (contract off): the
// lanes do each multiplication and addition on its own.
inline bool setup_ray(const cast_setup& cs, int px, int py, ray_run& s) {
#pragma clang fp contract(off)
    const ray ry = cs.cam->ray_through(px, py);
    interval whole = slab(ry, cs.whole_lo, cs.whole_hi);
    if (!cs.cam->ortho) whole.enter = std::max(whole.enter, 0.0);
    if (!(whole.enter <= whole.exit)) return false;
    const interval mine = slab(ry, cs.box_lo, cs.box_hi);
    if (!(mine.enter <= mine.exit)) return false;
    const double step = cs.step;
    // The jitter moves the first sample by a fraction of a step, or of the ray's length inside the
    // volume where that is shorter, so a ray through a volume one voxel thick keeps its sample.
    const double t0 = whole.enter + (cs.jitter ? pixel_jitter(px, py) * std::min(step, whole.exit - whole.enter) : 0.0);
    const double span = std::floor((whole.exit - t0) / step);
    if (span < 0) return false;
    const auto last = static_cast<std::int64_t>(std::min(span, 2.0e9));
    s = ray_run{{float(ry.origin[0]), float(ry.origin[1]), float(ry.origin[2])},
                {float(ry.dir[0]), float(ry.dir[1]), float(ry.dir[2])},
                float(t0),
                float(step),
                0,
                0};
    // The owned samples form one run of k (positions are monotone in k). The slab estimate,
    // widened by one step, covers every owned sample inside the clipped box whatever the
    // rounding; the exact test then trims samples another brick owns.
    const std::int64_t ka = std::clamp<std::int64_t>(static_cast<std::int64_t>(std::ceil((mine.enter - t0) / step)) - 1, 0, last);
    const std::int64_t kb = std::clamp<std::int64_t>(static_cast<std::int64_t>(std::floor((mine.exit - t0) / step)) + 1, 0, last);
    return trim_run(cs, s, ka, kb, last);
}

using f4 = float __attribute__((vector_size(16)));

// Four half floats to floats: F16C where this target has it.
inline f4 half4_to_f4(half4 h) {
    const hn::Full128<float> d4;
    const hn::Rebind<hwy::float16_t, decltype(d4)> dh;
    const auto v = hn::PromoteTo(d4, hn::LoadU(dh, reinterpret_cast<const hwy::float16_t*>(&h)));
    f4 r;
    hn::StoreU(v, d4, reinterpret_cast<float*>(&r));
    return r;
}

inline bool stop_requested(const cast_setup& cs) {
    // relaxed: the flag carries no data, only "stop soon"; a late sight of it costs one more row.
    return cs.stop != nullptr && cs.stop->load(std::memory_order_relaxed);
}

inline render_stats cast_scalar(const cast_setup& cs) {
    const brick& b = *cs.b;
    const camera& cam = *cs.cam;
    render_stats stats;
    const int lut_n = cs.lut_n;
    const float lut_scale = static_cast<float>(lut_n - 1);
    const f4* lut = reinterpret_cast<const f4*>(cs.lut);
    const dims3 D = b.volume_dims;
    // Interpolation: positions clamp to the volume, cell indices to [0, dims-2].
    const float pmax[3] = {float(D.x - 1), float(D.y - 1), float(D.z - 1)};
    const std::int64_t cmax[3] = {std::max<std::int64_t>(D.x - 2, 0), std::max<std::int64_t>(D.y - 2, 0),
                                  std::max<std::int64_t>(D.z - 2, 0)};
    const std::int64_t sx = b.size[0], sxy = b.size[0] * b.size[1];
    // Corner offsets: along an axis of one voxel the upper corner is the lower one.
    const std::int64_t ox = b.size[0] > 1 ? 1 : 0, oy = b.size[1] > 1 ? sx : 0, oz = b.size[2] > 1 ? sxy : 0;
    const std::int64_t up[3] = {b.size[0] > 1 ? 1 : 0, b.size[1] > 1 ? 1 : 0, b.size[2] > 1 ? 1 : 0};
    const half4* words = b.voxels.data();
    const float inv_value_scale = 1.0f / brick::value_scale;
    const std::int64_t cw = std::int64_t{1} << brick::cell_shift;
    const f4 inv_spacing{float(1 / cam.spacing[0]), float(1 / cam.spacing[1]), float(1 / cam.spacing[2]), 0.0f};
    const f4 light{float(cam.light[0]), float(cam.light[1]), float(cam.light[2]), 0.0f};
    constexpr float ambient = 0.3f, diffuse_k = 0.7f, specular_k = 0.35f;
    const float ert = cs.ert;
    // Pre-integrated classification: the table, and the value at a segment's front sample where
    // the previous sample did not leave it (the ray's first owned sample, or after a skip). That
    // sample may lie outside the core, in the ghost layer: its cell index is clamped to the data
    // box too, which only a position rounded a hair past the layer ever needs (the frame then
    // differs from the single-brick frame by that rounding, far below 1e-5).
    const bool preint = cs.preint != nullptr;
    const int pn = cs.preint_n;
    const float p_scale = static_cast<float>(pn - 1);
    const f4* ptab = reinterpret_cast<const f4*>(cs.preint);
    const std::int64_t lmax[3] = {std::max<std::int64_t>(b.size[0] - 2, 0), std::max<std::int64_t>(b.size[1] - 2, 0),
                                  std::max<std::int64_t>(b.size[2] - 2, 0)};
    // The same arithmetic as the sample below, so a value carried over and one computed here agree
    // to the bit (skipping changes nothing).
    // At fractional sample index kk (k -+ 0.5: a segment's ends).
    auto value_at = [&](const ray_run& s, float kk) {
        float p[3];
        const float t = madd(kk, s.dt, s.t0);
        for (int a = 0; a < 3; ++a) p[a] = madd(t, s.d[a], s.o[a]);
        std::int64_t i[3];
        float f[3];
        for (int a = 0; a < 3; ++a) {
            const float q = std::clamp(p[a], 0.0f, pmax[a]);
            const std::int64_t g = std::min(static_cast<std::int64_t>(q), cmax[a]);
            i[a] = std::clamp<std::int64_t>(g - b.data_box.lo[a], 0, lmax[a]);
            f[a] = q - static_cast<float>(i[a] + b.data_box.lo[a]);
        }
        const std::int64_t xp[2] = {b.order[0].part(i[0]), b.order[0].part(i[0] + up[0])};
        const std::int64_t yp[2] = {b.order[1].part(i[1]), b.order[1].part(i[1] + up[1])};
        const std::int64_t zp[2] = {b.order[2].part(i[2]), b.order[2].part(i[2] + up[2])};
        auto val = [&](int c) {
            const std::uint16_t code = words[xp[c & 1] + yp[(c >> 1) & 1] + zp[c >> 2]][3];
            return code == brick::nan_code ? std::numeric_limits<float>::quiet_NaN() : static_cast<float>(code) * inv_value_scale;
        };
        const float c0 = val(0), c1 = val(1), c2 = val(2), c3 = val(3), c4 = val(4), c5 = val(5), c6 = val(6), c7 = val(7);
        const float v00 = c0 + f[0] * (c1 - c0);
        const float v10 = c2 + f[0] * (c3 - c2);
        const float v01 = c4 + f[0] * (c5 - c4);
        const float v11 = c6 + f[0] * (c7 - c6);
        const float v0 = v00 + f[1] * (v10 - v00);
        const float v1 = v01 + f[1] * (v11 - v01);
        return v0 + f[2] * (v1 - v0);
    };

    std::uint64_t rays = 0, samples = 0, skipped = 0;  // locals, so the loop keeps them in registers
    for (int py = cs.r.y0; py < cs.r.y1; ++py) {
        if (stop_requested(cs)) {
            stats.stopped = true;
            break;
        }
        for (int px = cs.r.x0; px < cs.r.x1; ++px) {
            ray_run s;
            if (!setup_ray(cs, px, py, s)) continue;
            ++rays;
            const std::int64_t ka = s.ka, kb = s.kb;
            float p[3];
            // Per-ray constants of the macro-cell jump: multiplications instead of divisions,
            // and an axis the ray runs parallel to never limits the jump.
            float inv_d[3], never[3], face_off[3];
            for (int a = 0; a < 3; ++a) {
                inv_d[a] = s.d[a] != 0.0f ? 1.0f / s.d[a] : 0.0f;
                never[a] = s.d[a] != 0.0f ? 0.0f : std::numeric_limits<float>::infinity();
                face_off[a] = static_cast<float>(b.data_box.lo[a]) + (s.d[a] > 0 ? static_cast<float>(cw) : 0.0f) - s.o[a];
            }
            const float inv_dt = 1.0f / s.dt;
            f4 acc{0, 0, 0, 0};
            std::int64_t prev_k = ka - 2;  // the sample whose value prev_v holds (none yet)
            float prev_v = 0.0f;
            std::int64_t run_end = cs.skip_empty ? ka - 1 : kb;  // samples up to here lie in a visible macro cell
            for (std::int64_t k = ka; k <= kb; ++k) {
                s.at(k, p);
                std::int64_t i[3];
                float f[3];
                for (int a = 0; a < 3; ++a) {
                    const float q = std::clamp(p[a], 0.0f, pmax[a]);
                    i[a] = std::min(static_cast<std::int64_t>(q), cmax[a]);
                    f[a] = q - static_cast<float>(i[a]);
                    i[a] -= b.data_box.lo[a];
                }
                if (k > run_end) {
                    // Entering a macro cell: find the last sample before the ray leaves it.
                    const std::int64_t c = (i[0] >> brick::cell_shift) +
                                           b.cells[0] * ((i[1] >> brick::cell_shift) + b.cells[1] * (i[2] >> brick::cell_shift));
                    float t_exit = std::numeric_limits<float>::infinity();
                    for (int a = 0; a < 3; ++a) {
                        const float face = static_cast<float>((i[a] >> brick::cell_shift) << brick::cell_shift) + face_off[a];
                        t_exit = std::min(t_exit, face * inv_d[a] + never[a]);
                    }
                    const float kf = std::min(std::floor((t_exit - s.t0) * inv_dt), static_cast<float>(kb));
                    const auto k_exit = std::max(k, static_cast<std::int64_t>(kf));
                    if (!cs.visible[static_cast<std::size_t>(c)]) {
                        // Every sample in an invisible cell is exactly transparent (the cell's
                        // value range is widened by a voxel against rounding), so jumping over
                        // them changes no bit of the result.
                        skipped += static_cast<std::uint64_t>(k_exit - k) + 1;
                        k = k_exit;  // the loop's ++k moves past it
                        continue;
                    }
                    // A visible cell: its samples need no further check. Sampling one that rounds
                    // into the next cell is harmless; only skipping must be exact.
                    run_end = k_exit;
                }
                ++samples;
                // One 64-bit word a corner: the gradient (lanes 0..2) and the value code (lane 3),
                // at brick::word_index of the corner (corner c: x + (c & 1), y + (c >> 1 & 1), z + (c >> 2)).
                const std::int64_t xp[2] = {b.order[0].part(i[0]), b.order[0].part(i[0] + up[0])};
                const std::int64_t yp[2] = {b.order[1].part(i[1]), b.order[1].part(i[1] + up[1])};
                const std::int64_t zp[2] = {b.order[2].part(i[2]), b.order[2].part(i[2] + up[2])};
                auto word = [&](int c) { return words[xp[c & 1] + yp[(c >> 1) & 1] + zp[c >> 2]]; };
                auto val = [&](int c) {
                    const std::uint16_t code = word(c)[3];
                    return code == brick::nan_code ? std::numeric_limits<float>::quiet_NaN() : static_cast<float>(code) * inv_value_scale;
                };
                const float c0 = val(0), c1 = val(1), c2 = val(2), c3 = val(3), c4 = val(4), c5 = val(5), c6 = val(6), c7 = val(7);
                const float v00 = c0 + f[0] * (c1 - c0);
                const float v10 = c2 + f[0] * (c3 - c2);
                const float v01 = c4 + f[0] * (c5 - c4);
                const float v11 = c6 + f[0] * (c7 - c6);
                const float v0 = v00 + f[1] * (v10 - v00);
                const float v1 = v01 + f[1] * (v11 - v01);
                const float value = v0 + f[2] * (v1 - v0);
                // NaN (a NaN or infinite voxel nearby) takes the NaN colour, transparent unless the
                // transfer function has one; cast to int it would index the table anywhere.
                f4 e;
                if (preint) {
                    // The segment centred on sample k, from t_k - step/2 (front) to t_k + step/2
                    // (back): bilinear in the 2-D table. Its front is the previous sample's back
                    // where that was sampled. The ray's first and last samples have no front or
                    // back inside the volume (a clamped position there would read the face's
                    // values off the ray): the sample's own value stands in.
                    const float kf = static_cast<float>(k);
                    const float front = k == 0 ? value : prev_k == k - 1 ? prev_v : value_at(s, kf - 0.5f);
                    const float back = k == s.last ? value : value_at(s, kf + 0.5f);
                    prev_k = k;
                    prev_v = back;
                    // Two half segments, front to the sample and the sample to back (the table is for
                    // half a step), so a value peaking at the sample is not cut off.
                    auto lookup = [&](float va, float vb) {
                        const float xf = std::clamp(va, 0.0f, 1.0f) * p_scale, xb = std::clamp(vb, 0.0f, 1.0f) * p_scale;
                        const int fi = std::min(static_cast<int>(xf), pn - 2), bi = std::min(static_cast<int>(xb), pn - 2);
                        const float ff = xf - static_cast<float>(fi), fb = xb - static_cast<float>(bi);
                        const f4* r0 = ptab + static_cast<std::ptrdiff_t>(fi) * pn + bi;
                        const f4* r1 = r0 + pn;
                        const f4 e0 = r0[0] + fb * (r0[1] - r0[0]);
                        const f4 e1 = r1[0] + fb * (r1[1] - r1[0]);
                        return e0 + ff * (e1 - e0);
                    };
                    if (std::isnan(back) || std::isnan(front) || std::isnan(value)) {
                        if (!cs.nan_shows) continue;
                        const f4 h{cs.nan_rgba[0], cs.nan_rgba[1], cs.nan_rgba[2], cs.nan_rgba[3]};
                        e = h + (1.0f - h[3]) * h;
                    } else {
                        const f4 e1 = lookup(front, value), e2 = lookup(value, back);
                        e = e1 + (1.0f - e1[3]) * e2;
                    }
                } else if (std::isnan(value)) {
                    if (!cs.nan_shows) continue;
                    e = f4{cs.nan_rgba[0], cs.nan_rgba[1], cs.nan_rgba[2], cs.nan_rgba[3]};
                } else {
                    const float x = std::clamp(value, 0.0f, 1.0f) * lut_scale;
                    const int li = std::min(static_cast<int>(x), lut_n - 2);
                    const float lf = x - static_cast<float>(li);
                    e = lut[li] + lf * (lut[li + 1] - lut[li]);
                }
                const float alpha = e[3];
                if (alpha <= 0.0f) continue;

                if (cs.shaded) {
                    f4 gw;
                    if (cs.gradients_from_values) {
                        // The derivative of the trilinear interpolant, from the 8 values read.
                        auto lerp = [](float a, float b2, float t) { return a + t * (b2 - a); };
                        const float gx = ox ? lerp(lerp(c1 - c0, c3 - c2, f[1]), lerp(c5 - c4, c7 - c6, f[1]), f[2]) : 0.0f;
                        const float gy = oy ? lerp(lerp(c2 - c0, c3 - c1, f[0]), lerp(c6 - c4, c7 - c5, f[0]), f[2]) : 0.0f;
                        const float gz = oz ? lerp(lerp(c4 - c0, c5 - c1, f[0]), lerp(c6 - c2, c7 - c3, f[0]), f[1]) : 0.0f;
                        gw = f4{gx, gy, gz, 0.0f} * inv_spacing;
                    } else {
                        const half4 grad_only{0xFFFF, 0xFFFF, 0xFFFF, 0};  // lane 3 is the value code
                        auto cv = [&](int c) { return half4_to_f4(word(c) & grad_only); };
                        const f4 g00 = cv(0) + f[0] * (cv(1) - cv(0));
                        const f4 g10 = cv(2) + f[0] * (cv(3) - cv(2));
                        const f4 g01 = cv(4) + f[0] * (cv(5) - cv(4));
                        const f4 g11 = cv(6) + f[0] * (cv(7) - cv(6));
                        const f4 g0 = g00 + f[1] * (g10 - g00);
                        const f4 g1 = g01 + f[1] * (g11 - g01);
                        gw = (g0 + f[2] * (g1 - g0)) * inv_spacing;
                    }
                    const float len2 = gw[0] * gw[0] + gw[1] * gw[1] + gw[2] * gw[2];
                    float diffuse = ambient + diffuse_k, spec = 0.0f;
                    if (len2 > 1e-12f) {
                        const float ndl = std::abs(gw[0] * light[0] + gw[1] * light[1] + gw[2] * light[2]) / std::sqrt(len2);
                        diffuse = ambient + diffuse_k * ndl;
                        // Headlight: the half vector is the light, so the highlight is ndl^32. Below
                        // ndl = 0.25 it is under 1e-19 and its powers would go subnormal, which costs
                        // a hundred cycles an operation (measured: a third of the frame), so skip it.
                        if (ndl > 0.25f) {
                            const float s2 = ndl * ndl, s4 = s2 * s2, s8 = s4 * s4, s16 = s8 * s8;
                            spec = specular_k * s16 * s16 * alpha;
                        }
                    }
                    e = e * diffuse + f4{spec, spec, spec, 0.0f};
                    // Keep the sample a valid premultiplied colour (rgb <= alpha): the highlight
                    // saturates instead of glowing, and a frame's error bound under early ray
                    // termination stays (1 - T) per channel.
                    e[0] = std::min(e[0], alpha);
                    e[1] = std::min(e[1], alpha);
                    e[2] = std::min(e[2], alpha);
                    e[3] = alpha;
                }
                acc += (1.0f - acc[3]) * e;
                if (acc[3] >= ert) break;
            }
            float* o = cs.out->rgba.data() + 4 * (static_cast<std::size_t>(py) * static_cast<std::size_t>(cam.width) + static_cast<std::size_t>(px));
            o[0] = acc[0];
            o[1] = acc[1];
            o[2] = acc[2];
            o[3] = acc[3];
        }
    }
    stats.rays = rays;
    stats.samples = samples;
    stats.skipped = skipped;
    return stats;
}

}  // namespace tvvr::render::detail::HWY_NAMESPACE
HWY_AFTER_NAMESPACE();

#endif  // include guard
