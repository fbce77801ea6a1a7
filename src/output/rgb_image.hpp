// An 8-bit RGB picture: a frame over its background, what PNG files and movies hold.
#pragma once

#include <array>
#include <cstddef>
#include <vector>

#include "common/image.hpp"

namespace tvvr::output {

// Row-major, row 0 at the top, 3 bytes a pixel.
struct rgb_image {
    int width = 0, height = 0;
    std::vector<unsigned char> rgb;

    rgb_image() = default;
    rgb_image(int w, int h) : width(w), height(h), rgb(static_cast<std::size_t>(w) * static_cast<std::size_t>(h) * 3, 0) {}
    unsigned char* at(int x, int y) { return rgb.data() + (static_cast<std::size_t>(y) * static_cast<std::size_t>(width) + static_cast<std::size_t>(x)) * 3; }
    const unsigned char* at(int x, int y) const {
        return rgb.data() + (static_cast<std::size_t>(y) * static_cast<std::size_t>(width) + static_cast<std::size_t>(x)) * 3;
    }
    // Blends `colour` over pixel (x, y) with coverage `a` in [0, 1]; outside the picture, nothing.
    void blend(int x, int y, const std::array<unsigned char, 3>& colour, float a) {
        if (x < 0 || y < 0 || x >= width || y >= height || !(a > 0)) return;
        if (a > 1) a = 1;
        unsigned char* p = at(x, y);
        for (int c = 0; c < 3; ++c)
            p[c] = static_cast<unsigned char>(static_cast<float>(p[c]) + a * (static_cast<float>(colour[static_cast<std::size_t>(c)]) - static_cast<float>(p[c])) + 0.5f);
    }
};

// The premultiplied frame composited over `background` (linear values, no gamma curve, as the
// transfer function's colours are meant to be seen), rounded to 8 bits.
rgb_image over_background(const tvvr::image& frame, std::array<float, 3> background);

}  // namespace tvvr::output
