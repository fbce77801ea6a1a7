// Tick placement by the 1-2-5 rule, number and time formatting, and frame-relative geometry.
#include "output/layout.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>

namespace tvvr::output {

std::vector<double> nice_ticks(double lo, double hi, int max_ticks) {
    if (!(hi > lo) || max_ticks < 2 || !std::isfinite(lo) || !std::isfinite(hi)) return {lo};
    const double span = hi - lo;
    double step = 0;
    // The smallest 1-2-5 step that leaves at most max_ticks ticks inside [lo, hi].
    for (double p = std::pow(10.0, std::floor(std::log10(span / max_ticks))) / 10;; p *= 10) {
        for (double m : {1.0, 2.0, 5.0}) {
            const double s = m * p;
            const double n = std::floor(hi / s + 1e-9) - std::ceil(lo / s - 1e-9) + 1;
            if (n <= max_ticks) {
                step = s;
                break;
            }
        }
        if (step > 0) break;
    }
    std::vector<double> t;
    for (double k = std::ceil(lo / step - 1e-9); k * step <= hi + step * 1e-9; k += 1) t.push_back(k * step == 0 ? 0.0 : k * step);
    if (t.size() < 2) t = {lo, hi};  // a range narrower than any round step: its ends
    return t;
}

std::string tick_label(double value, double spacing) {
    char buf[64];
    const double mag = std::max(std::abs(value), std::abs(spacing));
    if (mag != 0 && (mag >= 1e6 || mag < 1e-3)) {
        std::snprintf(buf, sizeof buf, "%.3g", value);
        return buf;
    }
    int decimals = 0;
    if (spacing > 0) decimals = std::clamp(static_cast<int>(std::ceil(-std::log10(spacing) - 1e-9)), 0, 6);
    if (std::abs(value) < 0.5 * std::pow(10.0, -decimals)) value = 0;  // no "-0"
    std::snprintf(buf, sizeof buf, "%.*f", decimals, value);
    return buf;
}

std::string time_label(std::optional<double> time, int step, int steps) {
    char buf[64];
    if (time && std::isfinite(*time)) {
        const double a = std::abs(*time);
        if (a != 0 && (a >= 1e6 || a < 1e-2)) std::snprintf(buf, sizeof buf, "t = %.3e", *time);
        else std::snprintf(buf, sizeof buf, "t = %.2f", *time);
    } else {
        std::snprintf(buf, sizeof buf, "step %d / %d", step + 1, steps);
    }
    return buf;
}

annotation_layout layout_for(int width, int height) {
    annotation_layout l;
    const int side = std::min(width, height);
    l.font_px = std::max(9, side / 24);
    l.margin = std::max(3, side / 40);
    l.bar_w = std::max(6, side / 32);
    l.bar_h = std::max(16, height / 2);
    // Room for tick labels right of the bar: about six digits.
    l.bar_x = width - l.margin - 4 * l.font_px - l.bar_w;
    l.bar_y = (height - l.bar_h) / 2;
    l.time_x = l.margin;
    l.time_baseline = l.margin + l.font_px;
    l.title_baseline = l.margin + l.font_px;
    l.axes_len = std::max(8, side / 12);
    l.axes_cx = l.margin + l.axes_len + l.font_px / 2;
    l.axes_cy = height - l.margin - l.axes_len - l.font_px / 2;
    return l;
}

int legend_row(double value, double lo, double hi, int bar_y, int bar_h) {
    const double f = hi > lo ? (value - lo) / (hi - lo) : 0.0;
    return bar_y + static_cast<int>(std::lround((1.0 - std::clamp(f, 0.0, 1.0)) * (bar_h - 1)));
}

}  // namespace tvvr::output
