// A frame or partial frame: premultiplied RGBA floats, the currency of render, composite and output.
#pragma once

#include <cstddef>
#include <vector>

namespace tvvr {

// Row-major, row 0 at the top, 4 floats per pixel (r, g, b, a), colour premultiplied by alpha.
// A partial image of one brick has the size of the whole frame and is transparent (all zero)
// where the brick is not hit, so partial images composite pixel by pixel.
struct image {
    int width = 0, height = 0;
    std::vector<float> rgba;

    image() = default;
    image(int w, int h)
        : width(w), height(h), rgba(static_cast<std::size_t>(w) * static_cast<std::size_t>(h) * 4, 0.0f) {}
    std::size_t pixels() const { return static_cast<std::size_t>(width) * static_cast<std::size_t>(height); }
};

}  // namespace tvvr
