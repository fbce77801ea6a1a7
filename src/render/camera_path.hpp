// Camera paths: keyframes at frame numbers or physical times holding any of the camera's values,
// interpolated smoothly between them (a cubic Hermite spline per value through its keyframes).
#pragma once

#include <array>
#include <filesystem>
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
    // The transfer function from this keyframe on (a preset name, or a colour-map file: a relative
    // path is looked up beside the path's JSON first), and the opacity scale; between two
    // keyframes that set them the maps are blended and the scale interpolated (tf_at).
    std::optional<std::string> tf;
    std::optional<double> opacity_scale;
};

struct camera_path {
    bool by_time = false;  // keyframes at physical times ("time"), else at frame numbers ("frame")
    std::vector<camera_keyframe> keys;  // sorted by `at`, strictly increasing
    bool empty() const { return keys.empty(); }
    // Whether a keyframe sets the transfer function or the opacity scale.
    bool changes_tf() const;
};

// Reads --camera-path FILE: {"keyframes": [{"frame": 0, "azimuth": 30, ...}, ...]} (or the list
// alone). Keys: frame | time, azimuth, elevation, distance, fov, roll, zoom, focus [x, y, z]
// (world units), tf (a preset or a colour-map file), opacity_scale. Throws tvvr::error naming the
// file and the problem (unknown key, a keyframe with both or neither of frame and time, mixed
// kinds, positions not increasing, a non-number, a negative opacity scale).
camera_path load_camera_path(const std::string& path);

// What a keyframe's "tf" names, as the run loads it: a relative name that is a file beside the
// path's JSON is that file; anything else (a preset, an absolute or cwd-relative file) as given.
std::string keyframe_tf_source(const std::filesystem::path& path_file, const std::string& tf);

// A path of "time" keyframes placed on the series' steps: a keyframe at time t between the times
// of steps i and i + 1 lands at i + (t - t_i) / (t_{i+1} - t_i), so the camera follows physical
// time however unevenly the steps sample it. `times` holds every step's time (increasing);
// empty when the series has none. Throws tvvr::error naming `file` and the keyframe when the
// series has no times, or the keyframe's time lies outside them.
camera_path place_on_steps(const camera_path& by_time, const std::vector<double>& times, const std::string& file);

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
