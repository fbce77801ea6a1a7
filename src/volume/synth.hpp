// A deterministic analytic time-varying field for demos, tests and benchmarks: vortex rings
// and a twisted tube that move and deform over time, near 0 elsewhere (like vorticity magnitude).
#pragma once

#include <cstddef>
#include <filesystem>
#include <vector>

#include "volume/box.hpp"
#include "volume/scalar.hpp"

namespace tvvr {

// The field's value at normalised position (u, v, w) in [0,1]^3 and time tau in [0,1]:
// about 1 at the centre of a vortex core, falling off like a Gaussian, about 0 between.
float synth_value(float u, float v, float w, float tau);

// Step `step` of a `steps`-step series: native-endian voxels of `type`, x fastest. The field is
// sampled at voxel centres; tau = step / (steps - 1). f32 holds the field; u8 and u16 map [0,1]
// to their full range. Same arguments, same bytes, on every machine.
std::vector<std::byte> synth_step(dims3 dims, scalar_type type, int step, int steps);

// Writes `steps` NRRD files DIR/synth_NNN.nrrd (attached, raw, little endian, with min/max).
// Returns the seconds spent generating (not writing), for the report.
double write_synth_series(const std::filesystem::path& dir, dims3 dims, scalar_type type, int steps);

}  // namespace tvvr
