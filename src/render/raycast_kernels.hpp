// The two ray-casting kernels behind render_brick, each dispatched at run time to the widest
// instruction set of the CPU (Highway; tests and benchmarks force a target with
// hwy::SetSupportedTargetsForTest).
#pragma once

#include "render/raycast_setup.hpp"

namespace tvvr::render::detail {

// One ray per SIMD lane; a lane whose ray ends takes the next ray of the stream.
render_stats dispatch_simd(const cast_setup& cs);
// The scalar reference loop, compiled for the same target.
render_stats dispatch_scalar(const cast_setup& cs);

}  // namespace tvvr::render::detail
