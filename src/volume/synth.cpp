// The synthetic field: a sum of Gaussian-cored vortex rings and one twisted tube.
#include "volume/synth.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <exception>
#include <thread>

#include "common/error.hpp"
#include "common/stop_signal.hpp"
#include "volume/nrrd.hpp"

namespace tvvr {
namespace {

constexpr float pi = 3.14159265358979f;

struct ring {
    float cx, cy, cz;   // centre
    float nx, ny, nz;   // unit normal
    float radius, core; // ring radius and Gaussian core radius
    float strength;
};

// The rings travel along their normals, grow and tilt as tau goes from 0 to 1.
void rings_at(float tau, ring (&r)[3]) {
    const float t = tau * 2 * pi;
    r[0] = {0.30f + 0.40f * tau, 0.50f, 0.50f, 1, 0, 0, 0.18f + 0.06f * std::sin(t), 0.06f, 1.0f};
    const float a = 0.6f * std::sin(0.5f * t);
    r[1] = {0.50f, 0.70f - 0.35f * tau, 0.35f, std::sin(a), -std::cos(a), 0, 0.14f + 0.05f * tau, 0.055f, 0.9f};
    const float b = 0.4f + 0.8f * tau;
    r[2] = {0.45f, 0.40f, 0.75f - 0.30f * tau, 0, std::sin(b), std::cos(b), 0.10f + 0.04f * std::cos(t), 0.05f, 0.8f};
}

float ring_value(const ring& r, float u, float v, float w) {
    const float dx = u - r.cx, dy = v - r.cy, dz = w - r.cz;
    const float h = dx * r.nx + dy * r.ny + dz * r.nz;  // height above the ring's plane
    const float px = dx - h * r.nx, py = dy - h * r.ny, pz = dz - h * r.nz;
    const float rho = std::sqrt(px * px + py * py + pz * pz);
    const float d2 = (rho - r.radius) * (rho - r.radius) + h * h;
    const float s = d2 / (r.core * r.core);
    return s > 30 ? 0.0f : r.strength * std::exp(-s);
}

// A tube along z whose centre line winds around the axis; its twist grows with tau. Its centre
// and core depend on w and tau only, so a step computes them once a z-slice.
struct tube {
    float cx, cy, core;
};

tube tube_at(float w, float tau) {
    const float ang = 2 * pi * (1.0f + 1.5f * tau) * w + 2 * pi * tau;
    const float cx = 0.5f + 0.22f * std::cos(ang), cy = 0.5f + 0.22f * std::sin(ang);
    const float core = 0.04f + 0.02f * std::sin(pi * w);
    return {cx, cy, core};
}

float tube_value(const tube& t, float u, float v) {
    const float cx = t.cx, cy = t.cy, core = t.core;
    const float d2 = ((u - cx) * (u - cx) + (v - cy) * (v - cy)) / (core * core);
    return d2 > 30 ? 0.0f : 0.7f * std::exp(-d2);
}

}  // namespace

float synth_value(float u, float v, float w, float tau) {
    ring r[3];
    rings_at(tau, r);
    float s = tube_value(tube_at(w, tau), u, v);
    for (const auto& x : r) s += ring_value(x, u, v, w);
    return s;
}

std::vector<std::byte> synth_step(dims3 dims, scalar_type type, int step, int steps) {
    if (type != scalar_type::u8 && type != scalar_type::u16 && type != scalar_type::f32)
        throw error("synth: type must be u8, u16 or f32, got " + std::string(scalar_name(type)));
    if (dims.x < 1 || dims.y < 1 || dims.z < 1) throw error("synth: empty volume");
    const float tau = steps > 1 ? static_cast<float>(step) / static_cast<float>(steps - 1) : 0.0f;
    ring r[3];
    rings_at(tau, r);
    const std::size_t vs = scalar_size(type);
    std::vector<std::byte> out(static_cast<std::size_t>(dims.count()) * vs);
    const float sx = 1.0f / static_cast<float>(dims.x), sy = 1.0f / static_cast<float>(dims.y),
                sz = 1.0f / static_cast<float>(dims.z);
    // z-slices [z0, z1): each voxel is a function of its position alone, so slices can be made
    // on several threads and the bytes do not depend on how many.
    const auto slices = [&](std::int64_t z0, std::int64_t z1) {
        std::vector<float> row(static_cast<std::size_t>(dims.x));
        std::size_t o = static_cast<std::size_t>(z0 * dims.y * dims.x) * vs;
        for (std::int64_t z = z0; z < z1; ++z) {
            throw_if_stop_requested();  // a slice of a large step is a fraction of a second
            const float w = (static_cast<float>(z) + 0.5f) * sz;
            const tube tb = tube_at(w, tau);
            for (std::int64_t y = 0; y < dims.y; ++y) {
                const float v = (static_cast<float>(y) + 0.5f) * sy;
                for (std::int64_t x = 0; x < dims.x; ++x) {
                    const float u = (static_cast<float>(x) + 0.5f) * sx;
                    float s = tube_value(tb, u, v);
                    for (const auto& q : r) s += ring_value(q, u, v, w);
                    row[static_cast<std::size_t>(x)] = s;
                }
                for (float s : row) {
                    if (type == scalar_type::f32) {
                        std::memcpy(out.data() + o, &s, 4);
                    } else if (type == scalar_type::u8) {
                        out[o] = static_cast<std::byte>(std::lround(std::clamp(s, 0.0f, 1.0f) * 255.0f));
                    } else {
                        const auto q = static_cast<std::uint16_t>(std::lround(std::clamp(s, 0.0f, 1.0f) * 65535.0f));
                        std::memcpy(out.data() + o, &q, 2);
                    }
                    o += vs;
                }
            }
        }
    };
    // Steps of 4 M voxels and more are made on every core (1024^3 is ~30 core-seconds).
    const auto cores = static_cast<std::int64_t>(std::clamp(std::thread::hardware_concurrency(), 1u, 16u));
    const std::int64_t threads = dims.count() >= (std::int64_t{1} << 22) ? std::min(cores, dims.z) : 1;
    std::vector<std::exception_ptr> failed(static_cast<std::size_t>(threads));
    {
        std::vector<std::jthread> pool;
        for (std::int64_t i = 1; i < threads; ++i)
            pool.emplace_back([&, i] {
                try {
                    slices(dims.z * i / threads, dims.z * (i + 1) / threads);
                } catch (...) {
                    failed[static_cast<std::size_t>(i)] = std::current_exception();
                }
            });
        try {
            slices(0, dims.z / threads);
        } catch (...) {
            failed[0] = std::current_exception();
        }
    }
    for (const auto& e : failed)
        if (e) std::rethrow_exception(e);
    return out;
}

double write_synth_series(const std::filesystem::path& dir, dims3 dims, scalar_type type, int steps) {
    if (steps < 1) throw error("synth: --steps must be at least 1, got " + std::to_string(steps));
    std::error_code ec;
    std::filesystem::create_directories(dir, ec);
    if (ec) throw error(dir.string() + ": cannot create (" + ec.message() + ")");
    double gen = 0;
    for (int s = 0; s < steps; ++s) {
        const auto t0 = std::chrono::steady_clock::now();
        const auto v = synth_step(dims, type, s, steps);
        gen += std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
        nrrd_write_options o;
        // Header min/max are the data's own, so `info` and the renderer need no scan.
        double lo = 1e300, hi = -1e300;
        const std::size_t vs = scalar_size(type);
        for (std::size_t i = 0; i < v.size(); i += vs) {
            double x = 0;
            if (type == scalar_type::f32) { float f; std::memcpy(&f, v.data() + i, 4); x = f; }
            else if (type == scalar_type::u8) x = static_cast<double>(std::to_integer<unsigned>(v[i]));
            else { std::uint16_t q; std::memcpy(&q, v.data() + i, 2); x = q; }
            lo = std::min(lo, x);
            hi = std::max(hi, x);
        }
        o.range = value_range{lo, hi};
        char name[32];
        std::snprintf(name, sizeof name, "synth_%03d.nrrd", s);
        write_nrrd(dir / name, dims, type, v, o);
    }
    return gen;
}

}  // namespace tvvr
