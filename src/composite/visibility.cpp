// Visibility order: an in-order walk of the k-d tree choosing the near child first.
#include "composite/visibility.hpp"

namespace tvvr::composite {
namespace {

void walk(const decomposition& d, const render::camera& cam, int node, std::vector<int>& out) {
    const kd_node& n = d.tree[static_cast<std::size_t>(node)];
    if (n.brick >= 0) {
        out.push_back(n.brick);
        return;
    }
    // Left holds positions < split. It is nearer when the eye is below the plane, or when
    // parallel rays travel towards +axis; an eye on the plane (or rays along it) sees each
    // ray in one side only, so either order is right there.
    const bool left_first = cam.ortho ? cam.forward[n.axis] > 0 : cam.eye[n.axis] < static_cast<double>(n.split);
    walk(d, cam, left_first ? n.left : n.right, out);
    walk(d, cam, left_first ? n.right : n.left, out);
}

}  // namespace

std::vector<int> visibility_order(const decomposition& d, const render::camera& cam) {
    std::vector<int> out;
    out.reserve(d.cores.size());
    if (!d.tree.empty()) walk(d, cam, 0, out);
    return out;
}

}  // namespace tvvr::composite
