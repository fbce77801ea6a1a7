// Annotations drawn onto PNG and movie frames on the host after assembly: the colour legend,
// the time label, a title, the volume's outline and an axes triad, the last two projected with
// the frame's own camera. EXR frames never pass through here (their header carries the values).
#pragma once

#include <array>
#include <memory>
#include <optional>
#include <string>

#include "output/layout.hpp"
#include "output/rgb_image.hpp"
#include "output/text.hpp"
#include "render/camera.hpp"
#include "render/transfer_function.hpp"
#include "volume/scalar.hpp"

namespace tvvr::output {

// What --annotate and --title ask for. PNG and movie frames carry the time and legend by default.
struct annotation_set {
    bool time = true, legend = true, outline = false, axes = false;
    std::string title;
    bool any() const { return time || legend || outline || axes || !title.empty(); }
};

// "time,legend,outline,axes" (any subset, any order) or "none"; throws tvvr::error naming the
// unknown word and the known ones.
annotation_set parse_annotations(const std::string& list);

// What one frame's annotations show.
struct frame_label {
    int step = 0, steps = 1;       // the series step and the series' length
    std::optional<double> time;    // the step's physical time, when the series has one
    const render::camera* camera = nullptr;  // the camera the frame was rendered with (outline, axes)
};

// Draws annotations for one run. Owned and called by one thread (the host's frame writer).
class annotator {
public:
    // `range` is the value range the transfer function spans, in data units; `variable` names
    // the data (may be empty). The font is loaded here: a missing font fails before any frame.
    annotator(annotation_set what, const render::transfer_function& tf, value_range range, std::string variable,
              std::array<float, 3> background, int width, int height);
    ~annotator();
    annotator(const annotator&) = delete;
    annotator& operator=(const annotator&) = delete;

    void draw(rgb_image& img, const frame_label& label) const;

    // Text and line colour readable on the background: near-black on light, near-white on dark.
    static std::array<unsigned char, 3> ink_for(std::array<float, 3> background);

private:
    annotation_set what_;
    render::transfer_function tf_;
    value_range range_;
    std::string variable_;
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
std::optional<std::array<double, 2>> project(const render::camera& cam, const render::vec3& voxel_point);

}  // namespace tvvr::output
