// Small synthetic series on disk and the single-node reference frames the pipeline must match.
#pragma once

#include <cmath>
#include <filesystem>
#include <map>
#include <string>

#include "pipeline/animator.hpp"
#include "render/brick.hpp"
#include "render/raycast.hpp"
#include "render/transfer_function.hpp"
#include "support/temp_dir.hpp"
#include "volume/bricked.hpp"
#include "volume/series.hpp"
#include "volume/synth.hpp"

namespace tvvr::testing {

using tvvr::test::temp_dir;

// Options every test starts from: a small image, early termination off (partitioned frames
// then equal the single-brick frame within 1e-5), no files unless a test asks.
inline pipeline::options small_options(int P, int L) {
    pipeline::options o;
    o.flow.processors = P;
    o.flow.partitions = L;
    o.view.camera.width = 40;
    o.view.camera.height = 36;
    o.view.camera.orbit_deg_per_frame = 7;  // each step a different view: visibility order changes
    o.view.render.ert = 1.0;
    o.output.write_frames = false;
    o.flow.pin = runtime::pin_mode::automatic;
    return o;
}

// The frame of series step `step` rendered by one brick, in one thread, with no pipeline.
inline tvvr::image reference_frame(const series& s, int step, const pipeline::options& o) {
    const value_range range = pipeline::resolve_range(s, {.option = o.view.range}).range;
    const std::vector<std::byte> voxels = read_step(s, step);
    const box3 all = box3::whole(s.dims);
    const render::brick b = render::init_brick(voxels, s.type, all, all, s.dims, range);
    const render::camera cam = render::make_camera(o.view.camera, s.dims, s.spacing, step);
    const render::transfer_function tf = render::load_transfer_function(o.view.transfer_function, range);
    tvvr::image img;
    render::render_brick(b, cam, tf, o.view.render, img);
    return img;
}

inline float max_difference(const tvvr::image& a, const tvvr::image& b) {
    if (a.width != b.width || a.height != b.height) return INFINITY;
    float m = 0;
    for (std::size_t i = 0; i < a.rgba.size(); ++i) m = std::max(m, std::fabs(a.rgba[i] - b.rgba[i]));
    return m;
}

// Runs the animator and keeps every assembled frame by series step.
struct captured {
    pipeline::result result;
    std::map<int, tvvr::image> frames;
    int mixed = 0;  // a step delivered twice
};
inline captured run_capturing(const series& s, pipeline::options o) {
    captured c;
    pipeline::run_hooks hooks;
    hooks.on_image = [&c](int step, const tvvr::image& img) {
        if (!c.frames.emplace(step, img).second) ++c.mixed;
    };
    c.result = pipeline::animate(s, o, {}, hooks);
    return c;
}

}  // namespace tvvr::testing
