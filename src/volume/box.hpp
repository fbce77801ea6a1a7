// Integer boxes of voxels, the vocabulary of bricks, ghost layers and regions of a volume.
#pragma once

#include <algorithm>
#include <array>
#include <cstdint>

namespace tvvr {

// Sizes of a volume in voxels, x fastest in memory.
struct dims3 {
    std::int64_t x = 0, y = 0, z = 0;
    std::int64_t operator[](int a) const { return a == 0 ? x : a == 1 ? y : z; }
    std::int64_t count() const { return x * y * z; }  // callers check overflow at parse time
    friend bool operator==(const dims3&, const dims3&) = default;
};

// A half-open box of voxel indices [lo, hi) per axis.
struct box3 {
    std::array<std::int64_t, 3> lo{0, 0, 0};
    std::array<std::int64_t, 3> hi{0, 0, 0};

    std::int64_t extent(int a) const { return hi[a] - lo[a]; }
    std::int64_t count() const { return extent(0) * extent(1) * extent(2); }
    bool empty() const { return extent(0) <= 0 || extent(1) <= 0 || extent(2) <= 0; }
    bool contains(const box3& o) const {
        for (int a = 0; a < 3; ++a)
            if (o.lo[a] < lo[a] || o.hi[a] > hi[a]) return false;
        return true;
    }
    static box3 whole(dims3 d) { return box3{{0, 0, 0}, {d.x, d.y, d.z}}; }
    friend bool operator==(const box3&, const box3&) = default;
};

inline box3 intersect(const box3& a, const box3& b) {
    box3 r;
    for (int i = 0; i < 3; ++i) {
        r.lo[i] = std::max(a.lo[i], b.lo[i]);
        r.hi[i] = std::min(a.hi[i], b.hi[i]);
    }
    return r;
}

}  // namespace tvvr
