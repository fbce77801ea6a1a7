// voxel_range(): the finite minimum and maximum of one step's voxels, the range scan's pass over
// every voxel, in SIMD for the widest instruction set the CPU has.
#pragma once

#include <cstddef>
#include <span>

#include "common/value_range.hpp"
#include "volume/scalar.hpp"

namespace tvvr::pipeline {

// The least and greatest finite value of `voxels` (native order, `type`), as scan_range
// (volume/series.hpp, the scalar reference) gives it (a zero's sign aside): NaN and infinities
// are left out, and a step with no finite value at all is [0, 1]. The loop is compiled for every target Highway has and
// chosen at run time (AVX2, AVX-512 here); floats take the finite test and the min/max in
// vectors, where the scalar loop's branch per voxel ran at a third of the speed of the read
// that precedes it. Any thread; pure.
value_range voxel_range(std::span<const std::byte> voxels, scalar_type type);

}  // namespace tvvr::pipeline
