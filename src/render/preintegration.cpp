// The pre-integrated transfer-function table and its cache.
#include "render/preintegration.hpp"

#include <algorithm>
#include <cmath>

#include "common/error.hpp"

namespace tvvr::render {

namespace {

// An opacity of 1 is an infinite extinction: held just below it, so a segment's opacity stays a
// number (1 - 1e-7 at a step of one voxel; the 1-D table gives exactly 1 there).
constexpr double max_alpha = 1.0 - 1e-7;

double extinction(double alpha) { return -std::log1p(-std::min(alpha, max_alpha)); }

}  // namespace

preint_table make_preint_table(const transfer_function& tf, double step_voxels, int size) {
    if (size < 2) throw error("pre-integrated table needs at least 2 entries a side");
    if (!(step_voxels > 0)) throw error("sample step must be positive");
    constexpr int sub = 16;  // trapezoids per grid interval
    const auto n = static_cast<std::size_t>(size);
    const double dx = 1.0 / (size - 1);
    // Point values at the grid, and the prefix integrals of tau and of colour times tau.
    std::vector<std::array<double, 4>> point(n);  // r, g, b, tau
    std::vector<std::array<double, 4>> prefix(n);  // integral from 0 to x_i of r tau, g tau, b tau, tau
    preint_table t;
    t.size = size;
    t.nonzero_prefix.assign(2 * n, 0);  // 2n - 1 items, prefix counts 0..2n-1
    auto sample = [&](double x) {
        const auto c = tf.evaluate(std::clamp(x, 0.0, 1.0));
        const double tau = extinction(c[3]);
        return std::array<double, 4>{c[0] * tau, c[1] * tau, c[2] * tau, tau};
    };
    std::array<double, 4> acc{0, 0, 0, 0};
    for (std::size_t i = 0; i < n; ++i) {
        const double x = static_cast<double>(i) * dx;
        const auto c = tf.evaluate(std::clamp(x, 0.0, 1.0));
        const double tau = extinction(c[3]);  // as sample(x) has it
        point[i] = {c[0], c[1], c[2], tau};
        prefix[i] = acc;
        t.nonzero_prefix[2 * i + 1] = t.nonzero_prefix[2 * i] + (tau > 0 ? 1 : 0);
        if (i + 1 == n) break;
        // Trapezoids over [x_i, x_{i+1}]; the interval's item is non-zero when an inner value is.
        bool inner = false;
        std::array<double, 4> prev = sample(x), sum{0, 0, 0, 0};
        for (int k = 1; k <= sub; ++k) {
            const auto cur = k == sub ? sample(static_cast<double>(i + 1) * dx) : sample(x + dx * k / sub);
            if (k < sub && cur[3] > 0) inner = true;
            for (int ch = 0; ch < 4; ++ch) sum[static_cast<std::size_t>(ch)] += 0.5 * (prev[static_cast<std::size_t>(ch)] + cur[static_cast<std::size_t>(ch)]);
            prev = cur;
        }
        for (std::size_t ch = 0; ch < 4; ++ch) acc[ch] += sum[ch] * (dx / sub);
        t.nonzero_prefix[2 * i + 2] = t.nonzero_prefix[2 * i + 1] + (inner ? 1 : 0);
    }
    t.entries.resize(n * n);
    for (std::size_t i = 0; i < n; ++i)
        for (std::size_t j = 0; j < n; ++j) {
            std::array<float, 4>& e = t.entries[i * n + j];
            double tau, col[3];
            if (i == j) {
                tau = point[i][3];
                for (std::size_t ch = 0; ch < 3; ++ch) col[ch] = point[i][ch];
            } else {
                const std::size_t a = std::min(i, j), b = std::max(i, j);
                const double dt = prefix[b][3] - prefix[a][3];
                tau = dt / (static_cast<double>(b - a) * dx);
                for (std::size_t ch = 0; ch < 3; ++ch) col[ch] = dt > 0 ? (prefix[b][ch] - prefix[a][ch]) / dt : 0.0;
            }
            const double alpha = tau > 0 ? -std::expm1(-step_voxels * tau) : 0.0;
            for (std::size_t ch = 0; ch < 3; ++ch) e[ch] = static_cast<float>(std::clamp(col[ch], 0.0, 1.0) * alpha);
            e[3] = static_cast<float>(alpha);
        }
    if (tf.nan_color) {
        auto c = *tf.nan_color;
        const double a0 = std::clamp(c[3] * tf.opacity_scale, 0.0, 1.0);
        const double a = a0 >= 1.0 ? 1.0 : 1.0 - std::pow(1.0 - a0, step_voxels);
        t.nan_entry = {static_cast<float>(c[0] * a), static_cast<float>(c[1] * a), static_cast<float>(c[2] * a), static_cast<float>(a)};
    }
    return t;
}

bool preint_table::any_visible(float lo, float hi) const {
    // A bilinear lookup of values in [lo, hi] reads grid points floor(lo*(n-1)) .. floor(hi*(n-1))+1;
    // one more point each side for values an ulp outside [lo, hi].
    const int n = size;
    const int a = std::clamp(static_cast<int>(std::floor(lo * static_cast<float>(n - 1))) - 1, 0, n - 1);
    const int b = std::clamp(static_cast<int>(std::floor(hi * static_cast<float>(n - 1))) + 2, 0, n - 1);
    if (a > b) return false;
    // Items 2a .. 2b.
    return nonzero_prefix[static_cast<std::size_t>(2 * b + 1)] - nonzero_prefix[static_cast<std::size_t>(2 * a)] > 0;
}


}  // namespace tvvr::render
