// Recursive bisection of a volume into bricks (a k-d tree), one brick per node of a group.
#pragma once

#include <vector>

#include "volume/box.hpp"

namespace tvvr {

// One node of the k-d tree. An inner node splits its region at voxel plane `split` along
// `axis`: child `left` gets indices < split, child `right` the rest. A leaf has brick >= 0.
struct kd_node {
    int axis = -1;
    std::int64_t split = 0;
    int left = -1, right = -1;
    int brick = -1;
};

// The bricks of one decomposition.
//
// Ownership of samples (what makes a partitioned render equal the single-node render):
// the volume's continuous domain is [0, dims-1] per axis (voxel centres at integers).
// Brick i owns the sample positions p with core.lo <= p < core.hi on each axis, where the
// brick whose core.hi equals dims also owns p in [dims-1, dims). The cores tile the volume
// without overlap, so every sample belongs to exactly one brick.
//
// To interpolate anywhere in its core and take central differences at every voxel it
// interpolates, a brick needs voxels [core.lo - 1, core.hi + 2) per axis, clamped to the
// volume: its core, the voxel plane at core.hi, and a one-voxel ghost layer. That is data_box(i).
struct decomposition {
    dims3 dims;
    std::vector<box3> cores;     // indexed by brick id, which is also the node's rank in its group
    std::vector<kd_node> tree;   // tree[0] is the root
    box3 data_box(int brick) const;
    int size() const { return static_cast<int>(cores.size()); }
};

// Splits `dims` into n bricks of near-equal voxel counts: each step cuts the longest axis
// of a region so that its two children get floor(n/2) and ceil(n/2) bricks in proportion.
// Brick ids follow the tree's left-to-right leaf order, so the bricks of every subtree have
// consecutive ids; for n a power of two, siblings at depth d differ in bit (log2 n - 1 - d).
// Throws tvvr::error when n < 1 or a region would get an empty brick.
decomposition decompose(dims3 dims, int n);

}  // namespace tvvr
