// Front-to-back order of a decomposition's bricks for one view, from its k-d tree.
#pragma once

#include <array>
#include <vector>

#include "volume/decompose.hpp"

namespace tvvr::composite {

// What the order needs of a view, in voxel coordinates (render::camera has it all).
struct viewpoint {
    bool ortho = false;
    std::array<double, 3> eye{};      // perspective: the eye
    std::array<double, 3> forward{};  // orthographic: the direction of the parallel rays
};

// Brick ids, nearest first. At each split plane the side holding the eye (perspective) or the
// side the view direction leaves from (orthographic) comes first; this is exact for every ray
// of the view, also with the eye close to, on or between split planes, because each sample's
// owner is decided by the same half-open planes (decompose.hpp).
std::vector<int> visibility_order(const decomposition& d, const viewpoint& view);

}  // namespace tvvr::composite
