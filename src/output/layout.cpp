// Tick placement by the 1-2-5 rule, number and time formatting, and frame-relative geometry.
#include "output/layout.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <string_view>

#include "common/error.hpp"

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

std::vector<double> log_ticks(double lo, double hi, int max_ticks) {
    if (!(lo > 0 && hi > lo) || !std::isfinite(hi) || max_ticks < 2) return {lo};
    // Slack for float data: a range that ends at a decade as a float (0.01f is 0.00999999978)
    // keeps its tick there.
    const double l0 = std::log10(lo) - 1e-6, l1 = std::log10(hi) + 1e-6;
    const int k0 = static_cast<int>(std::ceil(l0)), k1 = static_cast<int>(std::floor(l1));
    std::vector<double> t;
    if (k1 - k0 + 1 >= 2) {
        const int every = std::max(1, (k1 - k0 + max_ticks - 2) / (max_ticks - 1));  // k0, k0 + every, ... up to k1
        for (int k = k0; k <= k1; k += every) t.push_back(std::pow(10.0, k));
        return t;
    }
    for (int k = static_cast<int>(std::floor(l0)); k <= k1; ++k)
        for (double m : {1.0, 2.0, 5.0}) {
            const double v = m * std::pow(10.0, k);
            if (std::log10(v) >= l0 && std::log10(v) <= l1) t.push_back(v);
        }
    if (static_cast<int>(t.size()) > max_ticks) {  // only 1 and 5 times, then the ends
        std::vector<double> fewer;
        for (double v : t)
            if (std::abs(v / std::pow(10.0, std::floor(std::log10(v) + 1e-9)) - 2.0) > 1e-9) fewer.push_back(v);
        t = fewer;
    }
    if (t.size() < 2 || static_cast<int>(t.size()) > max_ticks) t = {lo, hi};
    return t;
}

std::string log_tick_label(double value) {
    if (!(value > 0)) return tick_label(value, 0);
    const int k = static_cast<int>(std::floor(std::log10(value) + 1e-9));
    const double m = value / std::pow(10.0, k);
    char buf[64];
    const bool whole = std::abs(m - std::round(m)) < 1e-6;
    if (k >= -2 && k <= 3) std::snprintf(buf, sizeof buf, "%g", value);
    else if (whole) std::snprintf(buf, sizeof buf, "%de%d", static_cast<int>(std::round(m)), k);
    else std::snprintf(buf, sizeof buf, "%.2ge%d", m, k);
    return buf;
}

namespace {

// The time units tvvr converts between, in seconds, with the names UDUNITS and CF give them.
struct time_unit {
    std::string_view symbol;
    double seconds;
    std::initializer_list<std::string_view> names;
};
const time_unit time_units_known[] = {
    {"s", 1.0, {"s", "sec", "secs", "second", "seconds"}},
    {"ms", 1e-3, {"ms", "msec", "msecs", "millisecond", "milliseconds"}},
    {"us", 1e-6, {"us", "usec", "usecs", "microsecond", "microseconds"}},
    {"ns", 1e-9, {"ns", "nsec", "nsecs", "nanosecond", "nanoseconds"}},
    {"min", 60.0, {"min", "mins", "minute", "minutes"}},
    {"h", 3600.0, {"h", "hr", "hrs", "hour", "hours"}},
    {"d", 86400.0, {"d", "day", "days"}},
};
const time_unit* known_time_unit(std::string_view name) {
    for (const auto& u : time_units_known)
        for (auto n : u.names)
            if (n == name) return &u;
    return nullptr;
}

// A format with exactly one conversion of a double (%f, %e, %g, %a and their capitals, with
// flags, width and precision) and any number of "%%": what snprintf may take from text the user
// wrote without reading anything but the one double.
bool one_number_conversion(const std::string& f) {
    if (f.size() > 200) return false;
    int conversions = 0;
    for (std::size_t i = 0; i < f.size(); ++i) {
        if (f[i] != '%') continue;
        if (++i < f.size() && f[i] == '%') continue;
        while (i < f.size() && std::strchr("-+ #0", f[i])) ++i;
        for (int d = 0; i < f.size() && std::isdigit(static_cast<unsigned char>(f[i])); ++i)
            if (++d > 2) return false;
        if (i < f.size() && f[i] == '.') {
            ++i;
            for (int d = 0; i < f.size() && std::isdigit(static_cast<unsigned char>(f[i])); ++i)
                if (++d > 2) return false;
        }
        if (i >= f.size() || !std::strchr("fFeEgGaA", f[i])) return false;
        ++conversions;
    }
    return conversions == 1;
}

}  // namespace

time_axis make_time_axis(const std::string& format, const std::string& units, const std::string& series_units,
                         double largest_abs_time, bool has_times) {
    if (!has_times && !format.empty())
        throw usage_error("--time-format " + format + ": the series has no physical times (its frames are labelled by step)");
    if (!has_times && !units.empty())
        throw usage_error("--time-units " + units + ": the series has no physical times (its frames are labelled by step)");
    if (!format.empty() && !one_number_conversion(format))
        throw usage_error("--time-format " + format +
                          ": expected printf-style text with one conversion of the time (%f, %e or %g, with flags, "
                          "width and precision; %% for a percent sign), as \"t = %.3f\"");
    time_axis a;
    a.format = format;
    // CF: "UNIT since EPOCH"; the label is in UNIT, by its symbol when tvvr knows it.
    std::string base = series_units;
    if (const auto since = base.find(" since "); since != std::string::npos) base = base.substr(0, since);
    while (!base.empty() && base.back() == ' ') base.pop_back();
    while (!base.empty() && base.front() == ' ') base.erase(base.begin());
    const time_unit* from = known_time_unit(base);
    if (units == "none") return a;
    if (!units.empty()) {
        a.units = units;
        if (base.empty() || base == units) return a;
        const time_unit* to = known_time_unit(units);
        if (!from || !to)
            throw usage_error("--time-units " + units + ": cannot convert the series' times from \"" + series_units +
                              "\" (tvvr converts between s, ms, us, ns, min, h and d)");
        a.units = std::string(to->symbol);
        a.scale = from->seconds / to->seconds;
        return a;
    }
    a.units = from ? std::string(from->symbol) : base;
    if (from && from->seconds == 1.0 && std::isfinite(largest_abs_time) && largest_abs_time > 0)
        for (const char* smaller : {"ms", "us", "ns"}) {
            if (largest_abs_time * a.scale >= 0.1) break;
            const time_unit* u = known_time_unit(smaller);
            a.units = std::string(u->symbol);
            a.scale = 1.0 / u->seconds;
        }
    return a;
}

std::string time_label(std::optional<double> time, int step, int steps) { return time_label(time_axis{}, time, step, steps); }

std::string time_label(const time_axis& axis, std::optional<double> time, int step, int steps) {
    char buf[256];
    if (!time || !std::isfinite(*time)) {
        std::snprintf(buf, sizeof buf, "step %d / %d", step + 1, steps);
        return buf;
    }
    const double t = *time * axis.scale;
    const double a = std::abs(t);
#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wformat-nonliteral"  // checked by make_time_axis: one conversion of a double
    if (!axis.format.empty()) std::snprintf(buf, sizeof buf, axis.format.c_str(), t);
#pragma GCC diagnostic pop
    else if (a != 0 && (a >= 1e6 || a < 1e-2)) std::snprintf(buf, sizeof buf, "t = %.3e", t);
    else std::snprintf(buf, sizeof buf, "t = %.2f", t);
    std::string text = buf;
    if (!axis.units.empty()) text += " " + axis.units;
    return text;
}

std::string legend_caption(const std::string& name, int components, int component, const std::string& units,
                           bool hdf5_path) {
    std::string c = name;
    if (hdf5_path) {
        if (const auto slash = c.rfind('/'); slash != std::string::npos && slash + 1 < c.size()) c = c.substr(slash + 1);
    }
    if (component < 0) c += " Magnitude";
    else if (components > 1) c += component < 3 ? std::string(" ") + "XYZ"[component] : " " + std::to_string(component);
    if (!units.empty() && units != "1") c += " (" + units + ")";  // CF's "1": dimensionless
    return c;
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
