// Binary swap (Ma et al. 1994) for power-of-two groups.
#pragma once

#include <span>

#include "composite/schedule.hpp"

namespace tvvr::composite {

// log2(n) rounds; in round r rank i exchanges half of its current span with rank i ^ (1 << r),
// its sibling subtree in the k-d tree at that depth (decompose.hpp numbers bricks so), keeping
// the lower half when bit r of i is 0. Each rank ends owning 1/n of the frame.
schedule binary_swap(std::span<const int> order, std::int64_t pixels);

}  // namespace tvvr::composite
