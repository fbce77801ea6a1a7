// Direct send for groups of any size.
#pragma once

#include <span>

#include "composite/schedule.hpp"

namespace tvvr::composite {

// One round: rank i owns span i of n near-equal spans, sends every other rank its span of its
// own partial image, and blends the n - 1 pieces it receives outward from its own place in the
// visibility order (nearer ones over, farther ones under).
schedule direct_send(std::span<const int> order, std::int64_t pixels);

}  // namespace tvvr::composite
