// Front-to-back order of a decomposition's bricks for one view, from its k-d tree.
#pragma once

#include <vector>

#include "render/camera.hpp"
#include "volume/decompose.hpp"

namespace tvvr::composite {

// Brick ids, nearest first. At each split plane the side holding the eye (perspective) or the
// side the view direction leaves from (orthographic) comes first; this is exact for every ray
// of the view, also with the eye close to, on or between split planes, because each sample's
// owner is decided by the same half-open planes (decompose.hpp).
std::vector<int> visibility_order(const decomposition& d, const render::camera& cam);

}  // namespace tvvr::composite
