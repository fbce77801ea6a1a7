// The brick ray caster: per-ray sample ownership, macro-cell skipping, trilinear sampling, shading.
#include "render/raycast.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

#include "common/error.hpp"

namespace tvvr::render {
namespace {

using f4 = float __attribute__((vector_size(16)));
constexpr double inf = std::numeric_limits<double>::infinity();

// Ray parameter interval inside the closed box [lo, hi]; empty when t_enter > t_exit.
struct interval {
    double enter = -inf, exit = inf;
};
interval slab(const ray& r, const vec3& lo, const vec3& hi) {
    interval s;
    for (int a = 0; a < 3; ++a) {
        if (r.dir[a] == 0.0) {
            if (r.origin[a] < lo[a] || r.origin[a] > hi[a]) return {inf, -inf};
            continue;
        }
        double t1 = (lo[a] - r.origin[a]) / r.dir[a], t2 = (hi[a] - r.origin[a]) / r.dir[a];
        if (t1 > t2) std::swap(t1, t2);
        s.enter = std::max(s.enter, t1);
        s.exit = std::min(s.exit, t2);
    }
    return s;
}

// 3x3 inverse of the matrix with columns a, b, c (for projecting box corners to pixels).
struct mat3 {
    double m[3][3];
    vec3 apply(const vec3& v) const {
        return {m[0][0] * v[0] + m[0][1] * v[1] + m[0][2] * v[2], m[1][0] * v[0] + m[1][1] * v[1] + m[1][2] * v[2],
                m[2][0] * v[0] + m[2][1] * v[1] + m[2][2] * v[2]};
    }
};
bool invert_columns(const vec3& a, const vec3& b, const vec3& c, mat3& out) {
    const double det = a[0] * (b[1] * c[2] - b[2] * c[1]) - b[0] * (a[1] * c[2] - a[2] * c[1]) + c[0] * (a[1] * b[2] - a[2] * b[1]);
    if (std::abs(det) < 1e-300) return false;
    const double id = 1.0 / det;
    // Rows of the inverse are the cross products of the other two columns.
    const vec3 r0{b[1] * c[2] - b[2] * c[1], b[2] * c[0] - b[0] * c[2], b[0] * c[1] - b[1] * c[0]};
    const vec3 r1{c[1] * a[2] - c[2] * a[1], c[2] * a[0] - c[0] * a[2], c[0] * a[1] - c[1] * a[0]};
    const vec3 r2{a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]};
    for (int j = 0; j < 3; ++j) {
        out.m[0][j] = r0[j] * id;
        out.m[1][j] = r1[j] * id;
        out.m[2][j] = r2[j] * id;
    }
    return true;
}

// Pixels whose rays can meet box [lo, hi]: the bounding rectangle of its projected corners, with
// a margin; the whole frame when a corner is not in front of the eye.
struct rect {
    int x0, y0, x1, y1;  // half-open
};
rect screen_rect(const camera& cam, const vec3& lo, const vec3& hi) {
    rect all{0, 0, cam.width, cam.height};
    mat3 inv;
    if (!invert_columns(cam.ortho ? cam.pixel_dx : cam.corner, cam.ortho ? cam.pixel_dy : cam.pixel_dx,
                        cam.ortho ? cam.forward : cam.pixel_dy, inv))
        return all;
    double fx0 = inf, fy0 = inf, fx1 = -inf, fy1 = -inf;
    for (int i = 0; i < 8; ++i) {
        const vec3 q{(i & 1) ? hi[0] : lo[0], (i & 2) ? hi[1] : lo[1], (i & 4) ? hi[2] : lo[2]};
        double fx, fy;
        if (cam.ortho) {
            const vec3 s = inv.apply({q[0] - cam.corner[0], q[1] - cam.corner[1], q[2] - cam.corner[2]});
            fx = s[0];
            fy = s[1];
        } else {
            const vec3 s = inv.apply({q[0] - cam.eye[0], q[1] - cam.eye[1], q[2] - cam.eye[2]});
            if (s[0] <= 1e-9) return all;  // behind or at the eye: no bounded projection
            fx = s[1] / s[0];
            fy = s[2] / s[0];
        }
        fx0 = std::min(fx0, fx);
        fx1 = std::max(fx1, fx);
        fy0 = std::min(fy0, fy);
        fy1 = std::max(fy1, fy);
    }
    auto clampi = [](double v, int n) { return static_cast<int>(std::clamp(v, 0.0, static_cast<double>(n))); };
    return {clampi(std::floor(fx0) - 2, cam.width), clampi(std::floor(fy0) - 2, cam.height),
            clampi(std::ceil(fx1) + 2, cam.width), clampi(std::ceil(fy1) + 2, cam.height)};
}

// Position of sample k: the one formula every brick evaluates, with explicit fused multiply-adds
// so that no compiler contraction choice can make two bricks disagree on a sample's position.
struct sampler {
    float o[3], d[3], t0, dt;
    void at(std::int64_t k, float p[3]) const {
        const float t = std::fma(static_cast<float>(k), dt, t0);
        for (int a = 0; a < 3; ++a) p[a] = std::fma(t, d[a], o[a]);
    }
};

}  // namespace

render_stats render_brick(const brick& b, const camera& cam, const transfer_function& tf, const render_options& opt,
                          image& out) {
    if (!(opt.step_voxels > 0)) throw error("sample step must be positive");
    if (out.width != cam.width || out.height != cam.height || out.rgba.size() != out.pixels() * 4)
        out = image(cam.width, cam.height);
    else
        std::fill(out.rgba.begin(), out.rgba.end(), 0.0f);
    render_stats stats;

    const tf_table table = make_table(tf, opt.step_voxels);
    const int lut_n = static_cast<int>(table.entries.size());
    const float lut_scale = static_cast<float>(lut_n - 1);
    std::vector<f4> lut(table.entries.size());
    for (std::size_t i = 0; i < lut.size(); ++i)
        lut[i] = f4{table.entries[i][0], table.entries[i][1], table.entries[i][2], table.entries[i][3]};
    // NaN samples take the table's NaN colour (ParaView's NanColor) where it is not clear.
    const bool nan_shows = b.has_nan && table.nan_entry[3] > 0;
    const f4 nan_sample{table.nan_entry[0], table.nan_entry[1], table.nan_entry[2], table.nan_entry[3]};
    std::vector<unsigned char> visible(b.cell_range.size());
    for (std::size_t i = 0; i < visible.size(); ++i)
        visible[i] = nan_shows || table.any_visible(b.cell_range[i][0], b.cell_range[i][1]) ? 1 : 0;

    const dims3 D = b.volume_dims;
    const vec3 whole_lo{0, 0, 0}, whole_hi{double(D.x - 1), double(D.y - 1), double(D.z - 1)};
    // Owned region; the outer faces of the volume extend to infinity, so a sample that rounds a
    // hair outside the volume still has exactly one owner.
    float own_lo[3], own_hi[3];
    vec3 box_lo, box_hi;  // the owned region within the volume, as a closed box for slab tests
    for (int a = 0; a < 3; ++a) {
        own_lo[a] = b.core.lo[a] == 0 ? -std::numeric_limits<float>::infinity() : static_cast<float>(b.core.lo[a]);
        own_hi[a] = b.core.hi[a] == D[a] ? std::numeric_limits<float>::infinity() : static_cast<float>(b.core.hi[a]);
        box_lo[a] = static_cast<double>(b.core.lo[a]);
        box_hi[a] = std::min(static_cast<double>(b.core.hi[a]), whole_hi[a]);
    }
    auto owned = [&](const float p[3]) {
        return p[0] >= own_lo[0] && p[0] < own_hi[0] && p[1] >= own_lo[1] && p[1] < own_hi[1] && p[2] >= own_lo[2] &&
               p[2] < own_hi[2];
    };

    // Interpolation: positions clamp to the volume, cell indices to [0, dims-2].
    const float pmax[3] = {float(D.x - 1), float(D.y - 1), float(D.z - 1)};
    const std::int64_t cmax[3] = {std::max<std::int64_t>(D.x - 2, 0), std::max<std::int64_t>(D.y - 2, 0),
                                  std::max<std::int64_t>(D.z - 2, 0)};
    const std::int64_t sx = b.size[0], sxy = b.size[0] * b.size[1];
    // Corner offsets: along an axis of one voxel the upper corner is the lower one.
    const std::int64_t ox = b.size[0] > 1 ? 1 : 0, oy = b.size[1] > 1 ? sx : 0, oz = b.size[2] > 1 ? sxy : 0;
    const float* values = b.values.data();
    const half4* grads = b.gradients.data();
    const std::int64_t cw = std::int64_t{1} << brick::cell_shift;

    const f4 inv_spacing{float(1 / cam.spacing[0]), float(1 / cam.spacing[1]), float(1 / cam.spacing[2]), 0.0f};
    const f4 light{float(cam.light[0]), float(cam.light[1]), float(cam.light[2]), 0.0f};
    constexpr float ambient = 0.3f, diffuse_k = 0.7f, specular_k = 0.35f;
    const float ert = static_cast<float>(opt.ert);
    const double step = opt.step_voxels;

    // Clip to the bounding box of the visible macro cells (widened by a voxel): every owned sample
    // outside it is exactly transparent, so rays and ray ends outside it are never marched.
    {
        std::int64_t vlo[3] = {b.cells[0], b.cells[1], b.cells[2]}, vhi[3] = {-1, -1, -1};
        for (std::int64_t cz = 0; cz < b.cells[2]; ++cz)
            for (std::int64_t cy = 0; cy < b.cells[1]; ++cy)
                for (std::int64_t cx = 0; cx < b.cells[0]; ++cx) {
                    if (!visible[static_cast<std::size_t>(cx + b.cells[0] * (cy + b.cells[1] * cz))]) continue;
                    const std::int64_t c[3] = {cx, cy, cz};
                    for (int a = 0; a < 3; ++a) {
                        vlo[a] = std::min(vlo[a], c[a]);
                        vhi[a] = std::max(vhi[a], c[a]);
                    }
                }
        if (vhi[0] < 0) return stats;  // nothing this brick owns can be seen
        for (int a = 0; a < 3; ++a) {
            box_lo[a] = std::max(box_lo[a], static_cast<double>(b.data_box.lo[a] + (vlo[a] << brick::cell_shift) - 1));
            box_hi[a] = std::min(box_hi[a], static_cast<double>(b.data_box.lo[a] + ((vhi[a] + 1) << brick::cell_shift) + 1));
            if (box_lo[a] > box_hi[a]) return stats;
        }
    }

    const rect r = screen_rect(cam, box_lo, box_hi);
    std::uint64_t rays = 0, samples = 0, skipped = 0;  // locals, so the loop keeps them in registers
    for (int py = r.y0; py < r.y1; ++py) {
        for (int px = r.x0; px < r.x1; ++px) {
            const ray ry = cam.ray_through(px, py);
            interval whole = slab(ry, whole_lo, whole_hi);
            if (!cam.ortho) whole.enter = std::max(whole.enter, 0.0);
            if (!(whole.enter <= whole.exit)) continue;
            const interval mine = slab(ry, box_lo, box_hi);
            if (!(mine.enter <= mine.exit)) continue;
            const double t0 = whole.enter;
            const auto last = static_cast<std::int64_t>(std::floor((whole.exit - t0) / step));
            sampler s{{float(ry.origin[0]), float(ry.origin[1]), float(ry.origin[2])},
                      {float(ry.dir[0]), float(ry.dir[1]), float(ry.dir[2])},
                      float(t0),
                      float(step)};
            // The owned samples form one run of k (positions are monotone in k). The slab estimate,
            // widened by one step, covers every owned sample inside the clipped box whatever the
            // rounding; the exact test then trims samples another brick owns.
            std::int64_t ka = std::clamp<std::int64_t>(static_cast<std::int64_t>(std::ceil((mine.enter - t0) / step)) - 1, 0, last);
            std::int64_t kb = std::clamp<std::int64_t>(static_cast<std::int64_t>(std::floor((mine.exit - t0) / step)) + 1, 0, last);
            float p[3];
            while (ka <= kb && (s.at(ka, p), !owned(p))) ++ka;
            while (kb >= ka && (s.at(kb, p), !owned(p))) --kb;
            if (ka > kb) continue;
            ++rays;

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
            std::int64_t run_end = ka - 1;  // samples up to here lie in a visible macro cell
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
                    const auto k_exit = std::max(k, static_cast<std::int64_t>(std::floor((t_exit - s.t0) * inv_dt)));
                    if (!visible[static_cast<std::size_t>(c)]) {
                        // Every sample in an invisible cell is exactly transparent (the cell's
                        // value range is widened by a voxel against rounding), so jumping over
                        // them changes no bit of the result.
                        skipped += static_cast<std::uint64_t>(std::min(k_exit, kb) - k) + 1;
                        k = k_exit;  // the loop's ++k moves past it
                        continue;
                    }
                    // A visible cell: its samples need no further check. Sampling one that rounds
                    // into the next cell is harmless; only skipping must be exact.
                    run_end = k_exit;
                }
                ++samples;
                const std::int64_t base = i[0] + sx * i[1] + sxy * i[2];
                const float* v = values + base;
                const float v00 = v[0] + f[0] * (v[ox] - v[0]);
                const float v10 = v[oy] + f[0] * (v[oy + ox] - v[oy]);
                const float v01 = v[oz] + f[0] * (v[oz + ox] - v[oz]);
                const float v11 = v[oz + oy] + f[0] * (v[oz + oy + ox] - v[oz + oy]);
                const float v0 = v00 + f[1] * (v10 - v00);
                const float v1 = v01 + f[1] * (v11 - v01);
                const float value = v0 + f[2] * (v1 - v0);
                // NaN (a NaN or infinite voxel nearby) takes the NaN colour, transparent unless the
                // transfer function has one; cast to int it would index the table anywhere.
                f4 e;
                if (std::isnan(value)) {
                    if (!nan_shows) continue;
                    e = nan_sample;
                } else {
                    const float x = std::clamp(value, 0.0f, 1.0f) * lut_scale;
                    const int li = std::min(static_cast<int>(x), lut_n - 2);
                    const float lf = x - static_cast<float>(li);
                    e = lut[li] + lf * (lut[li + 1] - lut[li]);
                }
                const float alpha = e[3];
                if (alpha <= 0.0f) continue;

                if (opt.shaded) {
                    const half4* g = grads + base;
                    auto cv = [](half4 h) { return from_half4(h); };
                    const f4 g00 = cv(g[0]) + f[0] * (cv(g[ox]) - cv(g[0]));
                    const f4 g10 = cv(g[oy]) + f[0] * (cv(g[oy + ox]) - cv(g[oy]));
                    const f4 g01 = cv(g[oz]) + f[0] * (cv(g[oz + ox]) - cv(g[oz]));
                    const f4 g11 = cv(g[oz + oy]) + f[0] * (cv(g[oz + oy + ox]) - cv(g[oz + oy]));
                    const f4 g0 = g00 + f[1] * (g10 - g00);
                    const f4 g1 = g01 + f[1] * (g11 - g01);
                    const f4 gw = (g0 + f[2] * (g1 - g0)) * inv_spacing;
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
            float* o = out.rgba.data() + 4 * (static_cast<std::size_t>(py) * static_cast<std::size_t>(cam.width) + static_cast<std::size_t>(px));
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

}  // namespace tvvr::render
