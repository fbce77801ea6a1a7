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

// Ticks of a log scale (ParaView's and VisIt's log legends): the decades 10^k inside [lo, hi]
// (every second, fifth, ... when more than `max_ticks` fit), or 1, 2 and 5 times a power of ten
// where fewer than two decades lie inside; at least two where 0 < lo < hi, increasing.
std::vector<double> log_ticks(double lo, double hi, int max_ticks);

// A log tick's text: "1e-12", "0.01", "1", "100", "1e6", "2e-5".
std::string log_tick_label(double value);

// How the time label prints a physical time: `format` (printf-style, one conversion of a number;
// empty: tvvr's "t = %.2f", in exponent form beyond 1e-2 .. 1e6), the time multiplied by `scale`
// first, then " " + `units` when there are units.
struct time_axis {
    std::string format;
    std::string units;
    double scale = 1.0;
};

// The time axis of a run: the series' time units (CF "seconds since 2020-01-01" gives "s",
// "milliseconds since ..." "ms", other units as written) with --time-units and --time-format
// over them. Times in seconds whose largest magnitude is under 0.1 s are shown in ms, us or ns
// (the first where it is 0.1 or more: 0.0004 s is "0.40 ms"). --time-units converts between the
// time units s, ms, us, ns, min, h and d, labels times that have no units, and "none" drops the
// units. Throws tvvr::usage_error naming the option for a format that is not one conversion of a
// number, for units it cannot convert to, and for either option on a series without physical
// times (`has_times` false: frames are labelled by step).
time_axis make_time_axis(const std::string& format, const std::string& units, const std::string& series_units,
                         double largest_abs_time, bool has_times);

// "t = 12.50" when the step has a physical time, else "step 13 / 32" (steps counted from 1).
std::string time_label(std::optional<double> time, int step, int steps);
// The same on `axis`: "t = 0.40 ms".
std::string time_label(const time_axis& axis, std::optional<double> time, int step, int steps);

// The legend's caption as ParaView titles an array's colour legend: the name, then the component
// ("Magnitude" for component < 0; "X", "Y", "Z" for components 0 to 2 of an array with several;
// the number beyond), then the units in parentheses (not CF's "1", dimensionless): "velocity
// Magnitude", "velocity 3", "T (K)".
// `hdf5_path`: the name is an HDF5 dataset's path, of which the caption takes the last part.
std::string legend_caption(const std::string& name, int components, int component, const std::string& units,
                           bool hdf5_path = false);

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
