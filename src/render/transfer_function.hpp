// Transfer functions: colour and opacity over the normalized value range [0, 1], read the way
// ParaView applies a colour map (rescaled to the data range, its colour space, midpoint and
// sharpness, NaN colour), and the opacity-corrected table the ray caster samples.
#pragma once

#include <array>
#include <optional>
#include <string>
#include <vector>

#include "common/value_range.hpp"
#include "render/colour_space.hpp"
#include "render/value_scale.hpp"

namespace tvvr::render {

struct color_point {
    double x = 0;  // normalized value in [0, 1]
    double r = 0, g = 0, b = 0;
    bool operator==(const color_point&) const = default;
};
struct opacity_point {
    double x = 0;      // normalized value in [0, 1]
    double alpha = 0;  // opacity of one sample at a step of one voxel
    // ParaView's piecewise function: the segment to the next point reaches the mean of the two
    // opacities at `midpoint` (a fraction of the segment), and `sharpness` bends it from linear
    // (0) towards a step (1).
    double midpoint = 0.5, sharpness = 0.0;
    bool operator==(const opacity_point&) const = default;
};

// Points sorted by x; outside the first and last point the end values hold (ParaView's clamping).
struct transfer_function {
    std::string name;
    colour_space space = colour_space::rgb;
    std::vector<color_point> colors;
    std::vector<opacity_point> opacities;
    // ParaView's NanColor with its NanOpacity (1 where the file gives none): the colour of samples
    // that touch a NaN or infinite voxel. Without it such samples are transparent.
    std::optional<std::array<double, 4>> nan_color;
    // How data values are placed on the map (--scale): the init stage normalizes voxels with it,
    // and the legend spaces its ticks by it. The points above are over the normalized values.
    value_scale scale = value_scale::linear;
    // --opacity-scale: every opacity is multiplied by it (then clamped to 1).
    double opacity_scale = 1.0;

    // Straight (not premultiplied) colour and opacity at normalized value s.
    std::array<double, 4> evaluate(double s) const;
    // Equal maps give equal tables (the pre-integrated table cache keys on this).
    bool operator==(const transfer_function&) const = default;
};

// The opacity of ParaView's piecewise function (vtkPiecewiseFunction) at x between two points.
double piecewise_opacity(const opacity_point& a, const opacity_point& b, double x);

// Where a colour map's x values land (--tf-range).
enum class tf_placement {
    data_range,    // ParaView's "rescale to data range": the colour points' span maps onto the range
    preset_range,  // the x values are data values, placed through the range as they are
};

struct tf_request {
    std::string preset_or_path = "vorticity";  // a preset name or a ParaView colour-map JSON file
    std::string name;                          // --tf-name: which map of a file that holds several
    tf_placement placement = tf_placement::data_range;
    double opacity_scale = 1.0;
    // --scale log: colour and opacity through log10 of the value; the range must be positive.
    value_scale scale = value_scale::linear;
    // --nan-color and --nan-opacity: override the map's NanColor and NanOpacity (ParaView's
    // properties of those names); what they leave unset stays as the map has it.
    std::optional<std::array<double, 3>> nan_color;
    std::optional<double> nan_opacity;
};

// The built-in presets, tvvr's own first ("vorticity", the default: dark low values transparent,
// vortex cores opaque and warm), then ParaView's under ParaView's names ("Cool to Warm", ...).
std::vector<std::string> preset_names();

// A preset by name, or a ParaView colour-map JSON file (as exported by ParaView's colour map
// editor, or ParaView's own ColorMaps.json): a list of objects (or one object) with "RGBPoints"
// [x, r, g, b, ...], optionally "Points" [x, opacity, midpoint, sharpness, ...], "ColorSpace",
// "NanColor" [r, g, b] and "NanOpacity". Without "Points" the opacity is a ramp from 0 to 0.2 over
// the colour points. Both lists are placed with one map: by default the one that takes the colour
// points' span [x_first, x_last] onto `range` (ParaView's rescale), with tf_placement::preset_range
// the data values as written, placed on the request's scale. The request's NaN colour and opacity
// replace the map's. Throws tvvr::error naming the file and the problem for unreadable or
// malformed input, an unknown colour space, or a missing --tf-name; naming the option for a
// NaN opacity outside [0, 1], a NaN opacity above 0 for a map without NanColor (and no
// --nan-color), and a range that is not positive on the log scale.
transfer_function load_transfer_function(const tf_request& request, value_range range);
transfer_function load_transfer_function(const std::string& preset_or_path, value_range range);

// The transfer function a fraction `w` in [0, 1] of the way from `a` to `b` (a camera path that
// changes the colour map): both are sampled at `samples` evenly spaced values over [0, 1] (the
// ray caster's table size, so its entries are the blend exactly), the colours interpolated in the
// colour space the two maps share when it is RGB, HSV or Lab, else in Lab; the opacities (each
// map's own, before its opacity scale) linearly. The NaN colours blend when both have one, else
// the nearer map's holds. The result's opacity scale is `opacity_scale`; its scale is a's (the maps
// of one run share it). w = 0 gives `a`'s
// colours and opacities at the sample points, w = 1 `b`'s.
transfer_function blend(const transfer_function& a, const transfer_function& b, double w, double opacity_scale,
                        int samples = 1024);

// The lookup table the ray caster samples: `size` entries over [0, 1], premultiplied RGBA with
// opacity corrected for a step of `step_voxels` (alpha' = 1 - (1 - alpha)^step), so changing the
// step does not change the look.
struct tf_table {
    std::vector<std::array<float, 4>> entries;
    // nonzero_prefix[i] = number of entries j < i with alpha > 0: whether a value interval can
    // contribute anything is two lookups (empty-space skipping).
    std::vector<int> nonzero_prefix;
    // The sample of a NaN value, premultiplied and corrected like the entries; all zero when the
    // transfer function has no NaN colour.
    std::array<float, 4> nan_entry{0, 0, 0, 0};
    bool any_visible(float lo, float hi) const;
};
tf_table make_table(const transfer_function& tf, double step_voxels, int size = 1024);

}  // namespace tvvr::render
