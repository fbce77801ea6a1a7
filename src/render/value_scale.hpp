// How data values reach the normalized [0, 1] a transfer function is over: linearly, or through
// log10 of the value (ParaView's UseLogScale, VisIt's Log scaling).
#pragma once

#include <cmath>
#include <limits>

#include "common/names.hpp"
#include "common/value_range.hpp"

namespace tvvr::render {

enum class value_scale { linear, log };
inline constexpr enum_name<value_scale> value_scale_names[] = {{value_scale::linear, "linear"}, {value_scale::log, "log"}};

// Where data value v lies in `range` on `scale`, unclamped: (v - lo) / (hi - lo), or
// (log10 v - log10 lo) / (log10 hi - log10 lo). On the log scale a value <= 0 has no place and
// gives NaN (masked: drawn as NaN is); the range must then be positive (load_transfer_function
// refuses one that is not).
inline double normalized(double v, value_range range, value_scale scale) {
    if (scale == value_scale::linear) return (v - range.lo) / (range.hi - range.lo);
    if (!(v > 0)) return std::numeric_limits<double>::quiet_NaN();
    const double l0 = std::log10(range.lo);
    return (std::log10(v) - l0) / (std::log10(range.hi) - l0);
}

}  // namespace tvvr::render
