// The run's timeline: frames as points in the series' time, each between (or on) two steps.
#pragma once

#include <optional>
#include <string>
#include <vector>

#include <span>

#include "common/names.hpp"
#include "volume/scalar.hpp"
#include "volume/series.hpp"

namespace tvvr::pipeline {

// --time-interpolation: a frame between two steps blends their voxels (linear), or shows the
// closer step (nearest; halfway goes to the later one).
enum class time_interpolation { linear, nearest };
inline constexpr enum_name<time_interpolation> time_interpolation_names[] = {{time_interpolation::linear, "linear"},
                                                                              {time_interpolation::nearest, "nearest"}};

// --steps FIRST:LAST[:STRIDE]: series step indices, both ends inclusive (VisIt's movie wizard);
// last = -1 stands for the series' last step.
struct step_selection {
    int first = 0;
    int last = -1;
    int stride = 1;
};

// Parses FIRST:LAST[:STRIDE] (or FIRST alone, one step); throws tvvr::usage_error naming --steps.
step_selection parse_step_selection(const std::string& text);

// One frame of the timeline: its number (the frame files' and the CSV's), its time, and what it
// shows: step0 alone (weight 0), or (1 - weight) step0 + weight step1 voxel by voxel, weight in
// (0, 1), step0 < step1 the two selected steps around its time.
struct frame_point {
    int number = 0;
    double time = 0;
    int step0 = 0;
    int step1 = 0;
    float weight = 0;
    bool blends() const { return weight != 0.0f; }
    // The step the frame shows most of (step0 below a weight of 1/2, step1 from it): the step its
    // metrics row, EXR header and time label name.
    int nearest_step() const { return weight < 0.5f ? step0 : step1; }
    // Its position between the series' steps (step0 + weight (step1 - step0)): where a camera
    // path placed on the steps is evaluated.
    double step_position() const { return step0 + static_cast<double>(weight) * (step1 - step0); }
};

struct timeline {
    std::vector<int> steps;           // the selected series steps, increasing
    std::vector<double> step_times;   // their times: the files' physical times, else the step indices
    bool physical_times = false;      // step_times are the files' times
    time_interpolation interpolation = time_interpolation::linear;
    std::vector<frame_point> frames;  // frames[i].number == i

    int size() const { return static_cast<int>(frames.size()); }
};

// The timeline of `s`: the selected steps (all without `sel`), and `frames` frames spread evenly
// from the first selected step's time to the last's (0: one frame at each selected step's time).
// A frame within 1e-9 of a step's time (relative to the interval) is that step's alone, so frames
// at step times equal the step's own. Physical times are used when every selected step has one
// and they increase strictly; otherwise the step indices. One pass over steps and frames.
// Throws tvvr::error naming --steps or --frames for a selection outside the series, an empty one,
// a stride below 1, or frames below 1.
timeline make_timeline(const series& s, const std::optional<step_selection>& sel, int frames, time_interpolation interp);

// The type a blend of two steps of type `t` is held in: f32 for types of up to 16 bits and f32,
// f64 for the wider ones (their values need more than a float's 24 bits).
scalar_type blend_type(scalar_type t);

// out[i] = a[i] + weight (b[i] - a[i]), in double, stored as blend_type(t): voxel by voxel, the
// frame between two steps. a and b hold the same box of two steps (type t, native byte order);
// `out` holds as many voxels of blend_type(t). Pure; any thread (a node, on its own part).
// Vectorised for the CPU's widest instruction set, chosen at run time (blend.cpp); the same bits
// on every one.
void blend_voxels(std::span<const std::byte> a, std::span<const std::byte> b, scalar_type t, float weight,
                  std::span<std::byte> out);

}  // namespace tvvr::pipeline
