// Recursive bisection along the longest axis; see decompose.hpp for the ownership rules.
#include "volume/decompose.hpp"

#include <string>

#include "common/error.hpp"

namespace tvvr {
namespace {

int build(decomposition& d, const box3& region, int first_brick, int n) {
    const int index = static_cast<int>(d.tree.size());
    d.tree.push_back({});
    if (n == 1) {
        d.tree[index].brick = first_brick;
        d.cores[first_brick] = region;
        return index;
    }
    int axis = 0;
    for (int a = 1; a < 3; ++a)
        if (region.extent(a) > region.extent(axis)) axis = a;
    const int n_left = n / 2;
    const std::int64_t len = region.extent(axis);
    if (len < 2)
        throw error("cannot cut a " + std::to_string(d.dims.x) + "x" + std::to_string(d.dims.y) + "x" +
                    std::to_string(d.dims.z) + " volume into " + std::to_string(d.cores.size()) +
                    " bricks: a brick would be empty");
    std::int64_t split = region.lo[axis] + (len * n_left + n / 2) / n;  // rounded proportion
    split = std::clamp(split, region.lo[axis] + 1, region.hi[axis] - 1);
    box3 left = region, right = region;
    left.hi[axis] = split;
    right.lo[axis] = split;
    const int l = build(d, left, first_brick, n_left);
    const int r = build(d, right, first_brick + n_left, n - n_left);
    d.tree[index].axis = axis;
    d.tree[index].split = split;
    d.tree[index].left = l;
    d.tree[index].right = r;
    return index;
}

}  // namespace

box3 decomposition::data_box(int brick) const {
    // Samples in [lo, hi) interpolate voxels lo..hi; central differences at those voxels
    // read lo-1..hi+1. As a half-open box that is [lo-1, hi+2), clamped to the volume.
    box3 b = cores.at(brick);
    for (int a = 0; a < 3; ++a) {
        b.lo[a] -= 1;
        b.hi[a] += 2;
    }
    return intersect(b, box3::whole(dims));
}

decomposition decompose(dims3 dims, int n) {
    if (n < 1) throw error("cannot cut a volume into " + std::to_string(n) + " bricks: need at least 1");
    if (dims.x < 1 || dims.y < 1 || dims.z < 1) throw error("cannot cut an empty volume into bricks");
    decomposition d;
    d.dims = dims;
    d.cores.resize(static_cast<std::size_t>(n));
    d.tree.reserve(static_cast<std::size_t>(2 * n - 1));
    build(d, box3::whole(dims), 0, n);
    return d;
}

}  // namespace tvvr
