// What the live view's tests build their runs from: a metrics row with every stage's time set,
// and an opaque image of one colour (so a PNG's pixels can be checked).
#pragma once

#include <cstddef>

#include "common/image.hpp"
#include "metrics/metrics.hpp"

namespace tvvr::test {

// Frame `step` of group `group`, read at t and then one stage every 0.125 s (exact in binary, so
// the JSON and CSV round trips compare equal).
inline metrics::frame_record row(int step, int group, double t) {
    metrics::frame_record r;
    r.step = step;
    r.frame = step;  // frames are steps here: the live view keys by the frame's number
    r.group = group;
    r.read_start = t;
    r.read_end = t + 0.125;
    r.distributed = t + 0.25;
    r.init_end = t + 0.375;
    r.raycast_end = t + 0.5;
    r.composite_end = t + 0.625;
    r.assembled = t + 0.75;
    r.written = t + 0.875;
    return r;
}

inline tvvr::image solid(int w, int h, float r, float g, float b) {
    tvvr::image img(w, h);
    for (std::size_t i = 0; i < img.pixels(); ++i) {
        img.rgba[4 * i] = r;
        img.rgba[4 * i + 1] = g;
        img.rgba[4 * i + 2] = b;
        img.rgba[4 * i + 3] = 1.0f;
    }
    return img;
}

}  // namespace tvvr::test
