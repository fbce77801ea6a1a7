// The init stage's SIMD part: one row of gradients, dispatched at run time (Highway).
#pragma once

#include <cstdint>

namespace tvvr::render::detail {

// Neighbours of a voxel along an axis for a central difference, and 1 / their distance.
struct neighbours {
    std::int64_t minus, plus;
    float inv;
};

// One row of sx voxels: r is the row, rym/ryp and rzm/rzp the rows of its neighbours along y and
// z; out receives two 32-bit words a voxel (brick::voxels' layout: gx | gy << 16, gz | code << 16,
// the value code of r).
struct gradient_row {
    const float *r, *rym, *ryp, *rzm, *rzp;
    float yinv, zinv;
    neighbours x_lo, x_hi;  // the neighbours of x = 0 and x = sx - 1
    std::int64_t sx;
    std::uint32_t* out;  // the row's first voxel word; voxel x's is out + 2 * x_part(x)
    // brick::axis_order of x: x_part(x) = x (linear: x_shift 0) or, blocked (x_shift 3),
    // (x >> 3) * x_outer + (x & 7).
    int x_shift;
    std::int64_t x_outer;
    // Blocked order only: 2 * sx words of the caller's, the row in linear order before it goes to
    // its blocks (not a thread_local: glibc aborts when it cannot register a thread_local's
    // destructor, which a failed allocation on a node thread's first init turned into SIGABRT).
    std::uint32_t* scratch = nullptr;
};

void dispatch_gradients_of_row(const gradient_row& a);

}  // namespace tvvr::render::detail
