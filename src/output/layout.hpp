// Where annotations go and what they say: tick values and labels of a range, the time label,
// and the geometry of legend and labels relative to the frame. Pure: no drawing, no font.
#pragma once

#include <optional>
#include <string>
#include <vector>

namespace tvvr::output {

// Round values (1, 2 or 5 times a power of ten apart) inside [lo, hi], at most `max_ticks` of
// them and at least two where lo < hi, in increasing order.
std::vector<double> nice_ticks(double lo, double hi, int max_ticks);

// A tick's text: as many decimals as the spacing of the ticks needs (0.5 apart: one), no
// trailing noise ("0.30000000000000004" is "0.3"), "-0" printed as "0", exponent form for very
// large or very small magnitudes.
std::string tick_label(double value, double spacing);

// "t = 12.50" when the step has a physical time, else "step 13 / 32" (steps counted from 1).
std::string time_label(std::optional<double> time, int step, int steps);

// Pixel geometry of one frame's annotations (sizes relative to the frame).
struct annotation_layout {
    int font_px = 12;  // text height: the frame's smaller side / 24, at least 9
    int margin = 6;
    // The colour legend: a vertical bar at the right, half the frame high.
    int bar_x = 0, bar_y = 0, bar_w = 0, bar_h = 0;
    // Baseline of the time label (top left) and of the title (top centre).
    int time_x = 0, time_baseline = 0;
    int title_baseline = 0;
    // Centre and arm length of the axes triad (bottom left).
    int axes_cx = 0, axes_cy = 0, axes_len = 0;
};
annotation_layout layout_for(int width, int height);

// The pixel row of `value` on a legend bar from `bar_y` (top, hi) to bar_y + bar_h - 1 (bottom, lo).
int legend_row(double value, double lo, double hi, int bar_y, int bar_h);

}  // namespace tvvr::output
