// Camera paths: keyframes at frame numbers or physical times holding any of the camera's values,
// interpolated smoothly between them (a cubic Hermite spline per value through its keyframes).
#pragma once

#include <array>
#include <optional>
#include <string>
#include <vector>

#include "render/camera.hpp"

namespace tvvr::render {

// One keyframe: where it sits (a frame number, which is the series step, or a physical time) and
// the values it fixes; the others are left to the keyframes around it or to the command line.
struct camera_keyframe {
    double at = 0;  // frame number or physical time, by the path's kind
    std::optional<double> azimuth, elevation, distance, fov, roll, zoom;
    std::optional<std::array<double, 3>> focus;
};

struct camera_path {
    bool by_time = false;  // keyframes at physical times ("time"), else at frame numbers ("frame")
    std::vector<camera_keyframe> keys;  // sorted by `at`, strictly increasing
    bool empty() const { return keys.empty(); }
};

// Reads --camera-path FILE: {"keyframes": [{"frame": 0, "azimuth": 30, ...}, ...]} (or the list
// alone). Keys: frame | time, azimuth, elevation, distance, fov, roll, zoom, focus [x, y, z]
// (world units). A transfer function or opacity scale per keyframe ("tf", "opacity_scale") is
// refused by name: not implemented yet. Throws tvvr::error naming the file and the problem (unknown key, a keyframe with
// both or neither of frame and time, mixed kinds, positions not increasing, a non-number).
camera_path load_camera_path(const std::string& path);

// --orbit DEG as a path: the azimuth turns by DEG per frame from `base`'s azimuth (two
// keyframes, frame 0 and frame `last`, between which the spline is a straight line).
camera_path orbit_path(const camera_params& base, double deg_per_frame, int last_frame);

// The value of one spline through (x[i], v[i]) (x increasing) at position t: cubic Hermite with
// tangents from the neighbours (one-sided at the ends), the end values held outside. Equals v[i]
// at x[i]; continuous with a continuous first derivative in between.
double spline(const std::vector<double>& x, const std::vector<double>& v, double t);

// The camera parameters at position `at` (frame number or time, by the path's kind): every value
// a keyframe sets follows its spline, the rest stay as in `base`.
camera_params camera_at(const camera_path& path, const camera_params& base, double at);

}  // namespace tvvr::render
