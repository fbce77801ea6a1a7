// The view part of a run: the camera (or its path), the transfer function, the value range it
// maps and how rays sample, as asked.
#pragma once

#include <filesystem>
#include <optional>

#include "common/camera_params.hpp"
#include "common/value_range.hpp"
#include "render/raycast.hpp"
#include "render/transfer_function.hpp"

namespace tvvr::render {

// What a caller asks of the frames' views (pipeline::options::view); the run plan holds it
// checked (pipeline::run_plan::view) and derives each frame's view from it (pipeline::make_view).
struct view_settings {
    camera_params camera;
    std::filesystem::path camera_path;  // --camera-path: JSON keyframes (camera_path.hpp); --orbit is its shorthand
    tf_request transfer_function;       // --tf, --tf-name, --tf-range, --opacity-scale
    render_options render;              // --step, --shading, --sampling, --ert
    std::optional<value_range> range;   // --range lo,hi; else the headers', else a scan
    range_mode range_scope = range_mode::series;  // --range per-step: each frame by its own step's min/max
};

// The checks that need no volume, each throwing tvvr::error that names the option: --step in
// (0, 64], --ert in (0, 1], finite camera angles and a positive finite distance and zoom,
// --fov in (0, 180), a non-zero --up, --orbit without --camera-path, --range per-step without
// lo,hi and without --tf-range preset. The value of --range itself is checked by the plan
// (pipeline::check_range), the camera against the volume and the path by pipeline::make_plan.
void check(const view_settings& v);

}  // namespace tvvr::render
