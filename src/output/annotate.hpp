// Annotations drawn onto PNG and movie frames on the host after assembly: the colour legend,
// the time label, a title, the volume's outline and an axes triad, the last two projected with
// the frame's own camera. EXR frames never pass through here (their header carries the values).
#pragma once

#include <array>
#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "common/value_range.hpp"
#include "output/layout.hpp"
#include "output/rgb_image.hpp"
#include "output/text.hpp"

namespace tvvr::output {

// What --annotate and --title ask for. PNG and movie frames carry the time and legend by default.
struct annotation_set {
    bool time = true, legend = true, outline = false, axes = false;
    std::string title;
    // --legend-title: the legend's caption instead of the data's (its name, component and units).
    std::string legend_title;
    // --time-format and --time-units, as written (make_time_axis checks them against the series).
    std::string time_format, time_units;
    bool any() const { return time || legend || outline || axes || !title.empty(); }
};

// "time,legend,outline,axes" (any subset, any order) or "none"; throws tvvr::error naming the
// unknown word and the known ones.
annotation_set parse_annotations(const std::string& list);

using vec3 = std::array<double, 3>;

// How a frame's camera maps voxel coordinates (voxel centres at integers) to pixels, as the ray
// caster's camera (render::camera) casts its rays: perspective rays leave `eye` towards
// corner + u pixel_dx + v pixel_dy for continuous pixel position (u, v); orthographic rays start
// at corner + u pixel_dx + v pixel_dy and run along `forward`.
struct view {
    bool ortho = false;
    vec3 eye{}, corner{}, pixel_dx{}, pixel_dy{}, forward{};
    vec3 spacing{1, 1, 1};                 // world units of one voxel step per axis
    std::array<std::int64_t, 3> dims{1, 1, 1};  // the volume's voxels per axis
};

// What one frame's annotations show.
struct frame_label {
    int step = 0, steps = 1;       // the series step and the series' length
    std::optional<double> time;    // the step's physical time, when the series has one
    const view* camera = nullptr;  // the camera the frame was rendered with (outline, axes)
    // The frame's own value range (--range per-step: the legend's ticks are this step's, and it
    // says "per-step range"); nullopt: the run's.
    std::optional<value_range> own_range;
    // The frame's own legend colours (a camera path that changes the transfer function), laid
    // out as the annotator's `legend`; null: the run's.
    const std::vector<std::array<double, 4>>* legend = nullptr;
    // How the time label prints `time` (units, format); tvvr's default without one.
    const time_axis* axis = nullptr;
};

// Draws annotations for one run. Owned and called by one thread (the host's frame writer).
class annotator {
public:
    // `legend` holds the transfer function's straight RGBA at evenly spaced values from range.lo
    // (first) to range.hi (last), at least two; `range` is in data units; `variable` is the
    // legend's caption (may be empty; what.legend_title replaces it). With `log_scale` the
    // legend's values are evenly spaced in log10 (the map's --scale log) and its ticks sit at
    // decades. The font is loaded here: a missing font fails before any frame.
    annotator(annotation_set what, std::vector<std::array<double, 4>> legend, value_range range, std::string variable,
              std::array<float, 3> background, int width, int height, bool log_scale = false);
    ~annotator();
    annotator(const annotator&) = delete;
    annotator& operator=(const annotator&) = delete;

    void draw(rgb_image& img, const frame_label& label) const;

    // Text and line colour readable on the background: near-black on light, near-white on dark.
    static std::array<unsigned char, 3> ink_for(std::array<float, 3> background);

private:
    annotation_set what_;
    std::vector<std::array<double, 4>> legend_;
    std::array<double, 4> legend_at(const std::vector<std::array<double, 4>>& legend, double fraction) const;  // 0: lo, 1: hi
    value_range range_;
    std::string variable_;
    bool log_scale_ = false;
    std::array<float, 3> background_;
    std::array<unsigned char, 3> ink_;
    annotation_layout layout_;
    std::unique_ptr<font> font_;
};

// Draws an antialiased line of width about one pixel from (x0, y0) to (x1, y1), in pixel
// coordinates (pixel centres at +0.5).
void draw_line(rgb_image& img, double x0, double y0, double x1, double y1, const std::array<unsigned char, 3>& colour,
               float strength = 1.0f);

// Where a point in voxel coordinates lands on the frame of `cam` (pixel coordinates), or nothing
// when it lies at or behind the eye.
std::optional<std::array<double, 2>> project(const view& cam, const vec3& voxel_point);

}  // namespace tvvr::output
