// Transfer functions: piecewise-linear colour and opacity over the normalized value range [0, 1].
#pragma once

#include <array>
#include <string>
#include <vector>

#include "volume/scalar.hpp"

namespace tvvr::render {

struct color_point {
    double x = 0;  // normalized value in [0, 1]
    double r = 0, g = 0, b = 0;
};
struct opacity_point {
    double x = 0;      // normalized value in [0, 1]
    double alpha = 0;  // opacity of one sample at a step of one voxel
};

// Points sorted by x; outside the first and last point the end values hold.
struct transfer_function {
    std::string name;
    std::vector<color_point> colors;
    std::vector<opacity_point> opacities;

    // Straight (not premultiplied) colour and opacity at normalized value s.
    std::array<double, 4> evaluate(double s) const;
};

// The named presets, the first being the default ("vorticity": dark low values transparent,
// vortex cores opaque and warm, suited to the vorticity magnitude of turbulence).
std::vector<std::string> preset_names();

// A preset by name, or a ParaView colour-map JSON file (as exported by ParaView's colour map
// editor): a list of objects (or one object) with "RGBPoints" [x, r, g, b, ...] and optionally
// "Points" [x, opacity, midpoint, sharpness, ...]. Its x values are data values; `range` maps them
// to [0, 1] the way ParaView shows them for that range. Without "Points" the opacity is a ramp from
// 0 to 0.2 over the colour points' span. Midpoint and sharpness are ignored (linear segments).
// Throws tvvr::error naming the file and the problem for unreadable or malformed input.
transfer_function load_transfer_function(const std::string& preset_or_path, value_range range);

// The lookup table the ray caster samples: `size` entries over [0, 1], premultiplied RGBA with
// opacity corrected for a step of `step_voxels` (alpha' = 1 - (1 - alpha)^step), so changing the
// step does not change the look.
struct tf_table {
    std::vector<std::array<float, 4>> entries;
    // nonzero_prefix[i] = number of entries j < i with alpha > 0: whether a value interval can
    // contribute anything is two lookups (empty-space skipping).
    std::vector<int> nonzero_prefix;
    bool any_visible(float lo, float hi) const;
};
tf_table make_table(const transfer_function& tf, double step_voxels, int size = 1024);

}  // namespace tvvr::render
