// Pre-integrated classification (Engel, Kraus & Ertl 2001; after Max, Hanrahan & Crawfis 1990):
// the colour and opacity of a whole ray segment between two samples, looked up in a 2-D table
// by the values at its two ends, instead of one sample's colour standing for a step.
#pragma once

#include <array>
#include <memory>
#include <vector>

#include "render/transfer_function.hpp"

namespace tvvr::render {

// Entry (i, j), at entries[i * size + j], is the premultiplied RGBA of a segment `step_voxels`
// long along which the value runs linearly from x_i (the front sample, nearer the eye) to x_j
// (the back sample), x_i = i / (size - 1). With the transfer function's opacity alpha(s) (opacity
// scale applied, per voxel length as everywhere in tvvr) read as the extinction
// tau(s) = -ln(1 - alpha(s)), the segment's opacity is 1 - exp(-step * mean of tau over
// [x_i, x_j]) and its colour that opacity times the tau-weighted mean colour (the integral-function
// construction: two prefix integrals over the values). On the diagonal (i = j) that is exactly
// the 1-D table's opacity correction, 1 - (1 - alpha)^step with colour c * alpha', so at small
// steps, where front and back values meet, both modes converge to the same image.
struct preint_table {
    int size = 0;
    std::vector<std::array<float, 4>> entries;
    // The NaN colour as a sample of the 1-D table has it (a segment with a NaN end takes it).
    std::array<float, 4> nan_entry{0, 0, 0, 0};
    // Over 2 * size - 1 items, grid point i at 2i and the values strictly between x_i and x_{i+1}
    // at 2i + 1: nonzero_prefix[m] = the number of items < m where some evaluated opacity is above
    // zero. Entry (i, j) can be non-zero only if an item between 2i and 2j is.
    std::vector<int> nonzero_prefix;
    // Whether a segment whose two end values lie in [lo, hi] can be visible: the entries a bilinear
    // lookup of such a segment reads (one grid step of margin against rounding) are all zero
    // otherwise, so skipping it changes no bit.
    bool any_visible(float lo, float hi) const;
};

// Builds the table: `size` >= 2 grid values, the transfer function integrated over each grid
// interval with 16 trapezoids. Throws tvvr::error for size < 2 or a non-positive step.
preint_table make_preint_table(const transfer_function& tf, double step_voxels, int size = 256);


}  // namespace tvvr::render
