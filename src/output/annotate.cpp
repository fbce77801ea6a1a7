// Drawing of the legend, labels, outline and axes triad into an 8-bit frame.
#include "output/annotate.hpp"

#include <algorithm>
#include <cmath>
#include <sstream>

#include "common/error.hpp"

namespace tvvr::output {
namespace {

using colour = std::array<unsigned char, 3>;

double det3(const vec3& a, const vec3& b, const vec3& c) {
    return a[0] * (b[1] * c[2] - b[2] * c[1]) - b[0] * (a[1] * c[2] - a[2] * c[1]) + c[0] * (a[1] * b[2] - a[2] * b[1]);
}
// Solves [a b c] x = r by Cramer's rule; nothing when the columns are (nearly) dependent.
std::optional<vec3> solve(const vec3& a, const vec3& b, const vec3& c, const vec3& r) {
    const double d = det3(a, b, c);
    if (std::abs(d) < 1e-300) return std::nullopt;
    return vec3{det3(r, b, c) / d, det3(a, r, c) / d, det3(a, b, r) / d};
}
vec3 unit_world(const vec3& voxel_dir, const vec3& spacing) {
    const vec3 w{voxel_dir[0] * spacing[0], voxel_dir[1] * spacing[1], voxel_dir[2] * spacing[2]};
    const double n = std::sqrt(w[0] * w[0] + w[1] * w[1] + w[2] * w[2]);
    return n > 0 ? vec3{w[0] / n, w[1] / n, w[2] / n} : vec3{0, 0, 0};
}
colour mix(const colour& a, const colour& b, float t) {
    colour c;
    for (std::size_t i = 0; i < 3; ++i) c[i] = static_cast<unsigned char>(std::lround(a[i] + t * (b[i] - a[i])));
    return c;
}
colour to8(const std::array<float, 3>& c) {
    return {static_cast<unsigned char>(std::lround(std::clamp(c[0], 0.0f, 1.0f) * 255)),
            static_cast<unsigned char>(std::lround(std::clamp(c[1], 0.0f, 1.0f) * 255)),
            static_cast<unsigned char>(std::lround(std::clamp(c[2], 0.0f, 1.0f) * 255))};
}

}  // namespace

annotation_set parse_annotations(const std::string& list) {
    annotation_set s;
    s.time = s.legend = s.outline = s.axes = false;
    if (list == "none") return s;
    std::stringstream in(list);
    std::string word;
    bool any = false;
    while (std::getline(in, word, ',')) {
        if (word == "time") s.time = true;
        else if (word == "legend") s.legend = true;
        else if (word == "outline") s.outline = true;
        else if (word == "axes") s.axes = true;
        else throw error("--annotate " + list + ": unknown \"" + word + "\" (expected a list of time, legend, outline, axes, or none)");
        any = true;
    }
    if (!any) throw error("--annotate: empty (expected a list of time, legend, outline, axes, or none)");
    return s;
}

std::optional<std::array<double, 2>> project(const view& cam, const vec3& q) {
    // A ray's direction to continuous pixel position (u, v) is corner + u dx + v dy (perspective)
    // or the point corner + u dx + v dy + t forward lies on it (orthographic).
    if (cam.ortho) {
        const auto x = solve(cam.pixel_dx, cam.pixel_dy, cam.forward, {q[0] - cam.corner[0], q[1] - cam.corner[1], q[2] - cam.corner[2]});
        if (!x) return std::nullopt;
        return std::array<double, 2>{(*x)[0], (*x)[1]};
    }
    const auto x = solve(cam.corner, cam.pixel_dx, cam.pixel_dy, {q[0] - cam.eye[0], q[1] - cam.eye[1], q[2] - cam.eye[2]});
    if (!x || (*x)[0] <= 1e-9) return std::nullopt;
    return std::array<double, 2>{(*x)[1] / (*x)[0], (*x)[2] / (*x)[0]};
}

void draw_line(rgb_image& img, double x0, double y0, double x1, double y1, const colour& c, float strength) {
    // Wu-style: step along the major axis one pixel at a time, spread coverage over the two or
    // three pixels across it by their distance to the line.
    const double dx = x1 - x0, dy = y1 - y0;
    const bool steep = std::abs(dy) > std::abs(dx);
    const double len = std::max(std::abs(dx), std::abs(dy));
    if (!(len < 1e6)) return;  // off-screen projections of points near the eye
    const double across = std::sqrt(1 + (steep ? (dx * dx) / (dy * dy + 1e-300) : (dy * dy) / (dx * dx + 1e-300)));
    const int n = std::max(1, static_cast<int>(std::ceil(len)));
    for (int i = 0; i <= n; ++i) {
        const double t = static_cast<double>(i) / n;
        const double px = x0 + t * dx - 0.5, py = y0 + t * dy - 0.5;  // to pixel-centre coordinates
        const double major = steep ? py : px, minor = steep ? px : py;
        const int m = static_cast<int>(std::lround(major));
        for (int k = static_cast<int>(std::floor(minor)) - 1; k <= static_cast<int>(std::floor(minor)) + 2; ++k) {
            const double d = std::abs(k - minor) / across;
            const float cov = static_cast<float>(std::clamp(1.0 - d, 0.0, 1.0)) * strength;
            if (steep) img.blend(k, m, c, cov);
            else img.blend(m, k, c, cov);
        }
    }
}

std::array<unsigned char, 3> annotator::ink_for(std::array<float, 3> bg) {
    const float luminance = 0.2126f * bg[0] + 0.7152f * bg[1] + 0.0722f * bg[2];
    return luminance > 0.45f ? colour{20, 20, 20} : colour{235, 235, 235};
}

annotator::annotator(annotation_set what, std::vector<std::array<double, 4>> legend, value_range range, std::string variable,
                     std::array<float, 3> background, int width, int height, bool log_scale)
    : what_(std::move(what)), legend_(std::move(legend)), range_(range),
      variable_(what_.legend_title.empty() ? std::move(variable) : what_.legend_title), log_scale_(log_scale),
      background_(background), ink_(ink_for(background)), layout_(layout_for(width, height)) {
    if (what_.time || what_.legend || !what_.title.empty() || what_.axes) font_ = std::make_unique<font>(layout_.font_px);
}

annotator::~annotator() = default;

std::array<double, 4> annotator::legend_at(const std::vector<std::array<double, 4>>& legend, double f) const {
    if (legend.empty()) return {0, 0, 0, 0};
    if (legend.size() == 1) return legend.front();
    const double x = std::clamp(f, 0.0, 1.0) * static_cast<double>(legend.size() - 1);
    const std::size_t i = std::min(static_cast<std::size_t>(x), legend.size() - 2);
    const double w = x - static_cast<double>(i);
    std::array<double, 4> c;
    for (std::size_t k = 0; k < 4; ++k) c[k] = legend[i][k] + w * (legend[i + 1][k] - legend[i][k]);
    return c;
}

void annotator::draw(rgb_image& img, const frame_label& label) const {
    const annotation_layout& l = layout_;
    const colour bg8 = to8(background_);
    if (what_.outline && label.camera) {
        const view& cam = *label.camera;
        const vec3 hi{static_cast<double>(cam.dims[0] - 1), static_cast<double>(cam.dims[1] - 1), static_cast<double>(cam.dims[2] - 1)};
        auto corner = [&](int i) { return vec3{(i & 1) ? hi[0] : 0.0, (i & 2) ? hi[1] : 0.0, (i & 4) ? hi[2] : 0.0}; };
        for (int i = 0; i < 8; ++i)
            for (int bit : {1, 2, 4}) {
                if (i & bit) continue;
                const auto a = project(cam, corner(i)), b = project(cam, corner(i | bit));
                if (a && b) draw_line(img, (*a)[0], (*a)[1], (*b)[0], (*b)[1], mix(bg8, ink_, 0.7f));
            }
    }
    if (what_.axes && label.camera) {
        const view& cam = *label.camera;
        const vec3 right = unit_world(cam.pixel_dx, cam.spacing), down = unit_world(cam.pixel_dy, cam.spacing);
        const colour axis_colour[3] = {{230, 70, 60}, {70, 190, 70}, {80, 130, 255}};
        const char* names[3] = {"x", "y", "z"};
        for (int a = 0; a < 3; ++a) {
            const double sx = right[static_cast<std::size_t>(a)], sy = down[static_cast<std::size_t>(a)];
            const double ex = l.axes_cx + l.axes_len * sx, ey = l.axes_cy + l.axes_len * sy;
            draw_line(img, l.axes_cx, l.axes_cy, ex, ey, axis_colour[a]);
            draw_line(img, l.axes_cx + 0.6, l.axes_cy, ex + 0.6, ey, axis_colour[a], 0.5f);  // a little bolder
            const int tx = static_cast<int>(std::lround(ex + 0.35 * l.font_px * sx)) - font_->width(names[a]) / 2;
            const int ty = static_cast<int>(std::lround(ey + 0.35 * l.font_px * sy)) + font_->ascent() / 2;
            font_->draw(img, tx, ty, names[a], axis_colour[a]);
        }
    }
    if (what_.legend) {
        // The bar: each row the colour of its value; left of it, the opacity as a filled profile.
        const auto& legend = label.legend ? *label.legend : legend_;
        const value_range range = label.own_range.value_or(range_);
        double max_alpha = 0;
        for (int r = 0; r < l.bar_h; ++r)
            max_alpha = std::max(max_alpha, legend_at(legend, 1.0 - static_cast<double>(r) / std::max(1, l.bar_h - 1))[3]);
        const int prof_w = l.bar_w, prof_x = l.bar_x - prof_w - 2;
        for (int r = 0; r < l.bar_h; ++r) {
            const auto c = legend_at(legend, 1.0 - static_cast<double>(r) / std::max(1, l.bar_h - 1));
            const colour c8 = to8({static_cast<float>(c[0]), static_cast<float>(c[1]), static_cast<float>(c[2])});
            for (int x = 0; x < l.bar_w; ++x) img.blend(l.bar_x + x, l.bar_y + r, c8, 1.0f);
            if (max_alpha > 0) {
                const double w = c[3] / max_alpha * prof_w;
                for (int x = 0; x < prof_w; ++x) {
                    const double cover = std::clamp(w - (prof_w - 1 - x), 0.0, 1.0);  // filled from the bar leftwards
                    img.blend(prof_x + x, l.bar_y + r, c8, static_cast<float>(cover) * 0.85f);
                }
            }
        }
        const colour frame_ink = mix(bg8, ink_, 0.8f);
        draw_line(img, l.bar_x - 0.5, l.bar_y - 0.5, l.bar_x + l.bar_w + 0.5, l.bar_y - 0.5, frame_ink);
        draw_line(img, l.bar_x - 0.5, l.bar_y + l.bar_h + 0.5, l.bar_x + l.bar_w + 0.5, l.bar_y + l.bar_h + 0.5, frame_ink);
        draw_line(img, l.bar_x - 0.5, l.bar_y - 0.5, l.bar_x - 0.5, l.bar_y + l.bar_h + 0.5, frame_ink);
        draw_line(img, l.bar_x + l.bar_w + 0.5, l.bar_y - 0.5, l.bar_x + l.bar_w + 0.5, l.bar_y + l.bar_h + 0.5, frame_ink);
        const int max_ticks = std::max(2, static_cast<int>(l.bar_h / (1.8 * l.font_px)));
        // On the log scale the bar's rows are evenly spaced in log10 (as the map is), so the
        // ticks are placed by their logarithms.
        const bool log = log_scale_ && range.lo > 0 && range.hi > range.lo;
        const auto ticks = log ? log_ticks(range.lo, range.hi, max_ticks) : nice_ticks(range.lo, range.hi, max_ticks);
        const double spacing = ticks.size() > 1 ? ticks[1] - ticks[0] : range.hi - range.lo;
        for (double t : ticks) {
            const int row = log ? legend_row(std::log10(t), std::log10(range.lo), std::log10(range.hi), l.bar_y, l.bar_h)
                                : legend_row(t, range.lo, range.hi, l.bar_y, l.bar_h);
            const double tick_end = l.bar_x + l.bar_w + 0.5 + std::max(3, l.bar_w / 2);
            draw_line(img, l.bar_x + l.bar_w + 0.5, row + 0.5, tick_end, row + 0.5, frame_ink);
            font_->draw(img, static_cast<int>(tick_end) + 2, row + font_->ascent() / 2 - 1,
                        log ? log_tick_label(t) : tick_label(t, spacing), ink_);
        }
        if (!variable_.empty()) {
            const int w = font_->width(variable_);
            const int x = std::clamp(l.bar_x + l.bar_w / 2 - w / 2, 0, std::max(0, img.width - w - 1));
            font_->draw(img, x, l.bar_y - font_->descent() - l.font_px / 2, variable_, ink_);
        }
        if (label.own_range) {  // ticks that change from frame to frame must say so
            const std::string note = "per-step range";
            const int w = font_->width(note);
            const int x = std::clamp(l.bar_x + l.bar_w / 2 - w / 2, 0, std::max(0, img.width - w - 1));
            font_->draw(img, x, l.bar_y + l.bar_h + font_->ascent() + l.font_px / 2, note, ink_);
        }
    }
    int title_x = img.width;
    if (!what_.title.empty()) {
        title_x = std::max(0, (img.width - font_->width(what_.title)) / 2);
        font_->draw(img, title_x, l.title_baseline, what_.title, ink_);
    }
    if (what_.time) {
        const std::string text = label.axis ? time_label(*label.axis, label.time, label.step, label.steps)
                                            : time_label(label.time, label.step, label.steps);
        // Below the title where the two would meet.
        const bool clash = l.time_x + font_->width(text) + l.margin > title_x;
        const int baseline = l.time_baseline + (clash ? font_->ascent() + font_->descent() + l.margin / 2 : 0);
        font_->draw(img, l.time_x, baseline, text, ink_);
    }
}

}  // namespace tvvr::output
