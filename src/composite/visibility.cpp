// Visibility order: an in-order walk of the k-d tree choosing the near child first.
#include "composite/visibility.hpp"

namespace tvvr::composite {
namespace {

void walk(const decomposition& d, const viewpoint& view, int node, std::vector<int>& out) {
    const kd_node& n = d.tree[static_cast<std::size_t>(node)];
    if (n.brick >= 0) {
        out.push_back(n.brick);
        return;
    }
    // Left holds positions < split. It is nearer when the eye is below the plane, or when
    // parallel rays travel towards +axis; an eye on the plane (or rays along it) sees each
    // ray in one side only, so either order is right there.
    const bool left_first = view.ortho ? view.forward[n.axis] > 0 : view.eye[n.axis] < static_cast<double>(n.split);
    walk(d, view, left_first ? n.left : n.right, out);
    walk(d, view, left_first ? n.right : n.left, out);
}

}  // namespace

std::vector<int> visibility_order(const decomposition& d, const viewpoint& view) {
    std::vector<int> out;
    out.reserve(d.cores.size());
    if (!d.tree.empty()) walk(d, view, 0, out);
    return out;
}

}  // namespace tvvr::composite
