// What the ray-casting kernels share: the per-call set-up that raycast.cpp prepares once, and the
// helpers (slab test, sample positions) every kernel and every brick evaluates identically.
#pragma once

#include <algorithm>
#include <atomic>
#include <cmath>
#include <cstdint>
#include <limits>

#include "render/brick.hpp"
#include "render/camera.hpp"
#include "common/image.hpp"
#include "render/raycast.hpp"

namespace tvvr::render::detail {

constexpr double inf = std::numeric_limits<double>::infinity();

// Ray parameter interval inside the closed box [lo, hi]; empty when enter > exit.
struct interval {
    double enter = -inf, exit = inf;
};
inline interval slab(const ray& r, const vec3& lo, const vec3& hi) {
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

struct rect {
    int x0, y0, x1, y1;  // half-open
};

// Everything a kernel needs for one render_brick call; raycast.cpp fills it, the kernels only read
// it (and write `out`'s pixels of the rays they finish).
struct cast_setup {
    const brick* b = nullptr;
    const camera* cam = nullptr;
    const float* lut = nullptr;  // lut_n entries of premultiplied, step-corrected RGBA
    int lut_n = 0;
    const std::int32_t* visible = nullptr;  // per macro cell: 1 when the table shows any of its range
    double invisible_fraction = 0;  // of the macro cells in the clip box (raycast.cpp)
    bool all_visible = false;       // every macro cell of the brick is visible: nothing to skip
    bool nan_shows = false;     // NaN samples composite nan_rgba instead of being skipped
    float nan_rgba[4]{};        // the table's NaN entry: premultiplied, step-corrected
    bool skip_empty = true;
    bool shaded = true;
    bool gradients_from_values = false;  // render_options::gradient_source::from_values
    float ert = 1.0f;
    double step = 1.0;
    bool jitter = false;
    // Pre-integrated: preint_n * preint_n entries of premultiplied RGBA, row = front value; null
    // for one-sample classification through `lut`.
    const float* preint = nullptr;
    int preint_n = 0;
    vec3 whole_lo{}, whole_hi{};  // the whole volume box
    vec3 box_lo{}, box_hi{};      // the owned region, clipped to the visible macro cells
    float own_lo[3]{}, own_hi[3]{};  // the ownership test, outer faces at +-infinity
    rect r{};                     // the pixels whose rays can meet box
    const std::atomic<bool>* stop = nullptr;
    bool check_setup = false;  // render_options::check_setup
    render_options::simd_march march = render_options::simd_march::automatic;
    render_options::simd_prefetch prefetch = render_options::simd_prefetch::automatic;
    image* out = nullptr;
};

// A deterministic offset in [0, 1) of the first sample, a function of the global pixel only (so
// every brick of every decomposition shifts the same ray by the same amount): a 32-bit integer
// hash (lowbias32) of the pixel's coordinates, its top 24 bits as a fraction.
inline double pixel_jitter(int px, int py) {
    std::uint32_t h = static_cast<std::uint32_t>(px) * 0x9E3779B1u ^ static_cast<std::uint32_t>(py) * 0x85EBCA77u;
    h ^= h >> 16;
    h *= 0x7feb352du;
    h ^= h >> 15;
    h *= 0x846ca68bu;
    h ^= h >> 16;
    return static_cast<double>(h >> 8) * (1.0 / 16777216.0);
}

}  // namespace tvvr::render::detail
