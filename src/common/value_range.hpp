// The data values that map to the ends of the transfer function: what the readers report, the
// run's range (pipeline/range.hpp), the init stage's normalisation and the legend share it.
#pragma once

#include <cstdint>

namespace tvvr {

// lo maps to the transfer function's first entry and hi to its last, one range for a whole series.
struct value_range {
    double lo = 0.0, hi = 1.0;
};

// --range per-step normalises each frame by its own step's min/max; otherwise one range holds
// for every frame of the run.
enum class range_mode : std::uint8_t { series, per_step };

}  // namespace tvvr
