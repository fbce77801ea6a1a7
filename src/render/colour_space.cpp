// Colour-space conversions and interpolation: sRGB <-> CIELAB (D65), Moreland's Msh, HSV.
#include "render/colour_space.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>

#include "common/error.hpp"

namespace tvvr::render {
namespace {

using v3 = std::array<double, 3>;

// D65 reference white in XYZ, the one VTK's vtkMath uses (Y normalized to 1).
constexpr v3 white{0.9505, 1.0, 1.089};

double srgb_to_linear(double c) { return c > 0.04045 ? std::pow((c + 0.055) / 1.055, 2.4) : c / 12.92; }
double linear_to_srgb(double c) { return c > 0.0031308 ? 1.055 * std::pow(c, 1.0 / 2.4) - 0.055 : 12.92 * c; }

double lab_f(double t) { return t > 0.008856 ? std::cbrt(t) : 7.787 * t + 16.0 / 116.0; }
double lab_f_inv(double t) {
    const double t3 = t * t * t;
    return t3 > 0.008856 ? t3 : (t - 16.0 / 116.0) / 7.787;
}

v3 lab_to_msh(const v3& lab) {
    const double m = std::sqrt(lab[0] * lab[0] + lab[1] * lab[1] + lab[2] * lab[2]);
    const double s = m > 0.001 ? std::acos(std::clamp(lab[0] / m, -1.0, 1.0)) : 0.0;
    const double h = s > 0.001 ? std::atan2(lab[2], lab[1]) : 0.0;
    return {m, s, h};
}
v3 msh_to_lab(const v3& msh) {
    return {msh[0] * std::cos(msh[1]), msh[0] * std::sin(msh[1]) * std::cos(msh[2]), msh[0] * std::sin(msh[1]) * std::sin(msh[2])};
}

// Moreland's hue adjustment: interpolating from a saturated colour towards an unsaturated one of
// larger magnitude, the hue of the unsaturated end is spun so that the path stays perceptually even.
double adjust_hue(const v3& msh, double unsaturated_m) {
    if (msh[0] >= unsaturated_m - 0.1) return msh[2];
    const double spin = msh[1] * std::sqrt(unsaturated_m * unsaturated_m - msh[0] * msh[0]) / (msh[0] * std::sin(msh[1]));
    return msh[2] > -0.3 * std::numbers::pi ? msh[2] + spin : msh[2] - spin;
}

double hue_distance(double a, double b) {
    const double d = std::abs(a - b);
    return d > std::numbers::pi ? 2 * std::numbers::pi - d : d;
}

rgb diverging(const rgb& a, const rgb& b, double s) {
    v3 m1 = lab_to_msh(rgb_to_lab(a)), m2 = lab_to_msh(rgb_to_lab(b));
    // Two saturated, distinctly different colours: pass through an unsaturated white midpoint.
    if (m1[1] > 0.05 && m2[1] > 0.05 && hue_distance(m1[2], m2[2]) > 0.33 * std::numbers::pi) {
        const double mid = std::max({m1[0], m2[0], 88.0});
        if (s < 0.5) {
            m2 = {mid, 0, 0};
            s *= 2;
        } else {
            m1 = {mid, 0, 0};
            s = 2 * s - 1;
        }
    }
    if (m1[1] < 0.05 && m2[1] > 0.05) m1[2] = adjust_hue(m2, m1[0]);
    else if (m2[1] < 0.05 && m1[1] > 0.05) m2[2] = adjust_hue(m1, m2[0]);
    v3 m;
    for (int i = 0; i < 3; ++i) m[static_cast<std::size_t>(i)] = (1 - s) * m1[static_cast<std::size_t>(i)] + s * m2[static_cast<std::size_t>(i)];
    return lab_to_rgb(msh_to_lab(m));
}

v3 rgb_to_hsv(const rgb& c) {
    const double mx = std::max({c[0], c[1], c[2]}), mn = std::min({c[0], c[1], c[2]});
    const double v = mx, d = mx - mn;
    const double sat = mx > 0 ? d / mx : 0;
    double h = 0;
    if (d > 0) {
        if (mx == c[0]) h = (c[1] - c[2]) / d;
        else if (mx == c[1]) h = 2 + (c[2] - c[0]) / d;
        else h = 4 + (c[0] - c[1]) / d;
        h /= 6;
        if (h < 0) h += 1;
    }
    return {h, sat, v};
}
rgb hsv_to_rgb(const v3& hsv) {
    const double h = (hsv[0] - std::floor(hsv[0])) * 6, s = hsv[1], v = hsv[2];
    const int i = std::min(static_cast<int>(h), 5);
    const double f = h - i, p = v * (1 - s), q = v * (1 - s * f), t = v * (1 - s * (1 - f));
    switch (i) {
        case 0: return {v, t, p};
        case 1: return {q, v, p};
        case 2: return {p, v, t};
        case 3: return {p, q, v};
        case 4: return {t, p, v};
        default: return {v, p, q};
    }
}

rgb clamp01(const rgb& c) { return {std::clamp(c[0], 0.0, 1.0), std::clamp(c[1], 0.0, 1.0), std::clamp(c[2], 0.0, 1.0)}; }

}  // namespace

colour_space parse_colour_space(const std::string& name, const std::string& where) {
    if (name == "RGB") return colour_space::rgb;
    if (name == "HSV") return colour_space::hsv;
    if (name == "Lab" || name == "CIELAB") return colour_space::lab;
    if (name == "Diverging") return colour_space::diverging;
    if (name == "Step") return colour_space::step;
    throw error(where + ": \"ColorSpace\": \"" + name +
                "\" is not supported (tvvr interpolates in RGB, HSV, Lab, CIELAB, Diverging or Step)");
}

const char* colour_space_name(colour_space s) {
    switch (s) {
        case colour_space::rgb: return "RGB";
        case colour_space::hsv: return "HSV";
        case colour_space::lab: return "Lab";
        case colour_space::diverging: return "Diverging";
        case colour_space::step: return "Step";
    }
    return "?";
}

std::array<double, 3> rgb_to_lab(const rgb& c) {
    const double r = srgb_to_linear(c[0]), g = srgb_to_linear(c[1]), b = srgb_to_linear(c[2]);
    // sRGB primaries to XYZ (IEC 61966-2-1).
    const double x = 0.4124 * r + 0.3576 * g + 0.1805 * b;
    const double y = 0.2126 * r + 0.7152 * g + 0.0722 * b;
    const double z = 0.0193 * r + 0.1192 * g + 0.9505 * b;
    const double fx = lab_f(x / white[0]), fy = lab_f(y / white[1]), fz = lab_f(z / white[2]);
    return {116 * fy - 16, 500 * (fx - fy), 200 * (fy - fz)};
}

rgb lab_to_rgb(const std::array<double, 3>& lab) {
    const double fy = (lab[0] + 16) / 116, fx = fy + lab[1] / 500, fz = fy - lab[2] / 200;
    const double x = white[0] * lab_f_inv(fx), y = white[1] * lab_f_inv(fy), z = white[2] * lab_f_inv(fz);
    const double r = 3.2406 * x - 1.5372 * y - 0.4986 * z;
    const double g = -0.9689 * x + 1.8758 * y + 0.0415 * z;
    const double b = 0.0557 * x - 0.2040 * y + 1.0570 * z;
    rgb c{linear_to_srgb(r), linear_to_srgb(g), linear_to_srgb(b)};
    // Out of gamut: scaled back by the largest component, hue kept (as VTK's XYZToRGB does).
    const double mx = std::max({c[0], c[1], c[2]});
    if (mx > 1) c = {c[0] / mx, c[1] / mx, c[2] / mx};
    return clamp01(c);
}

rgb interpolate(colour_space space, const rgb& a, const rgb& b, double s) {
    switch (space) {
        case colour_space::rgb: return {a[0] + s * (b[0] - a[0]), a[1] + s * (b[1] - a[1]), a[2] + s * (b[2] - a[2])};
        case colour_space::step: return s > 0 ? b : a;
        case colour_space::lab: {
            const auto la = rgb_to_lab(a), lb = rgb_to_lab(b);
            return lab_to_rgb({la[0] + s * (lb[0] - la[0]), la[1] + s * (lb[1] - la[1]), la[2] + s * (lb[2] - la[2])});
        }
        case colour_space::hsv: {
            auto ha = rgb_to_hsv(a), hb = rgb_to_hsv(b);
            // The short way round the hue circle.
            if (hb[0] - ha[0] > 0.5) ha[0] += 1;
            else if (ha[0] - hb[0] > 0.5) hb[0] += 1;
            return clamp01(hsv_to_rgb({ha[0] + s * (hb[0] - ha[0]), ha[1] + s * (hb[1] - ha[1]), ha[2] + s * (hb[2] - ha[2])}));
        }
        case colour_space::diverging: return diverging(a, b, s);
    }
    return a;
}

}  // namespace tvvr::render
