// Analytic fields generated in memory, for tests and benchmarks: no reader, no files.
#pragma once

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <cstring>
#include <functional>
#include <span>
#include <vector>

#include "volume/box.hpp"

namespace tvvr::render::testing {

// Samples f(x, y, z) at every voxel centre (integer coordinates), x fastest.
inline std::vector<float> sample_field(dims3 d, const std::function<float(double, double, double)>& f) {
    std::vector<float> v(static_cast<std::size_t>(d.count()));
    std::size_t i = 0;
    for (std::int64_t z = 0; z < d.z; ++z)
        for (std::int64_t y = 0; y < d.y; ++y)
            for (std::int64_t x = 0; x < d.x; ++x) v[i++] = f(double(x), double(y), double(z));
    return v;
}

// A vorticity-magnitude-like field: four tilted, wavy vortex rings (Gaussian tubes around circles)
// of different radii, plus a faint swirl so the low end of the transfer function has something.
// `phase` moves the rings, so consecutive time steps differ. Values lie in about [0, 1].
inline std::vector<float> vortex_rings(dims3 d, double phase = 0.0) {
    struct ring {
        double cx, cy, cz, radius, tube, nx, ny, nz, strength, wobble;
    };
    const double s = static_cast<double>(std::max({d.x, d.y, d.z}) - 1);
    const ring rings[] = {
        {0.40, 0.45, 0.32 + 0.05 * phase, 0.28, 0.040, 0.3, 0.2, 1.0, 1.0, 0.04},
        {0.62, 0.58, 0.64 - 0.05 * phase, 0.20, 0.034, 1.0, 0.4, 0.3, 0.9, 0.03},
        {0.30, 0.30, 0.72, 0.13, 0.026, 0.2, 1.0, 0.5, 0.75, 0.02},
        {0.72, 0.25, 0.30, 0.11, 0.022, -0.6, 0.5, 0.6, 0.6, 0.02},
    };
    return sample_field(d, [&](double x, double y, double z) {
        const double px = x / s, py = y / s, pz = z / s;
        double v = 0.08 * (1 + std::sin(9 * px + 2 * phase) * std::sin(7 * py) * std::sin(5 * pz)) * 0.5;
        for (const ring& r : rings) {
            const double nl = std::sqrt(r.nx * r.nx + r.ny * r.ny + r.nz * r.nz);
            const double nx = r.nx / nl, ny = r.ny / nl, nz = r.nz / nl;
            const double qx = px - r.cx, qy = py - r.cy, qz = pz - r.cz;
            const double h = qx * nx + qy * ny + qz * nz;  // height above the ring plane
            const double rho = std::sqrt(std::max(qx * qx + qy * qy + qz * qz - h * h, 0.0));  // distance from the axis
            // A wavy core (a Kelvin wave on the ring), so the tube is not a perfect torus.
            const double angle = std::atan2(qy * nz - qz * ny, qx - h * nx);
            const double hw = h - r.wobble * std::sin(5 * angle + 3 * phase);
            const double dist2 = (rho - r.radius) * (rho - r.radius) + hw * hw;
            v += r.strength * std::exp(-dist2 / (2 * r.tube * r.tube));
        }
        return static_cast<float>(std::min(v, 1.0));
    });
}

// The raw bytes of box `b` of a float volume `whole` of size `d`: what a brick message carries.
inline std::vector<std::byte> extract(std::span<const float> whole, dims3 d, const box3& b) {
    std::vector<std::byte> out(static_cast<std::size_t>(b.count()) * sizeof(float));
    std::size_t o = 0;
    const auto row = static_cast<std::size_t>(b.extent(0)) * sizeof(float);
    for (std::int64_t z = b.lo[2]; z < b.hi[2]; ++z)
        for (std::int64_t y = b.lo[1]; y < b.hi[1]; ++y) {
            std::memcpy(out.data() + o, whole.data() + (b.lo[0] + d.x * (y + d.y * z)), row);
            o += row;
        }
    return out;
}

}  // namespace tvvr::render::testing
