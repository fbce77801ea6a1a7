// Renders a frame of an analytic field with n bricks, the way a group does, in one thread.
#pragma once

#include "composite/in_memory.hpp"
#include "composite/visibility.hpp"
#include "render/raycast.hpp"
#include "render/testing_fields.hpp"
#include "volume/decompose.hpp"

namespace tvvr::composite::testing {

struct scene {
    dims3 dims{40, 36, 32};
    std::vector<float> field = render::testing::vortex_rings(dims);
    render::transfer_function tf = render::load_transfer_function("vorticity", {0, 1});
};

inline tvvr::image render_frame(const scene& s, const render::camera& cam, int n, strategy kind,
                                const render::render_options& opt, exchange_record* record = nullptr) {
    const decomposition d = decompose(s.dims, n);
    std::vector<tvvr::image> partials(static_cast<std::size_t>(n));
    for (int i = 0; i < n; ++i) {
        const box3 db = d.data_box(i);
        const auto b = render::init_brick(render::testing::extract(s.field, s.dims, db), scalar_type::f32, db,
                                          d.cores[static_cast<std::size_t>(i)], s.dims, {0, 1});
        render::render_brick(b, cam, s.tf, opt, partials[static_cast<std::size_t>(i)]);
    }
    const auto order = visibility_order(d, {cam.ortho, cam.eye, cam.forward});
    const auto sched = make_schedule(kind, order, static_cast<std::int64_t>(cam.width) * cam.height);
    return run_in_memory(sched, std::move(partials), record);
}

inline double max_difference(const tvvr::image& a, const tvvr::image& b) {
    double m = 0;
    for (std::size_t i = 0; i < a.rgba.size(); ++i) m = std::max(m, static_cast<double>(std::abs(a.rgba[i] - b.rgba[i])));
    return m;
}

}  // namespace tvvr::composite::testing
