// Binary swap: pairs of sibling subtrees swap halves, deepest level first.
#include "composite/binary_swap.hpp"

#include <string>

#include "common/error.hpp"

namespace tvvr::composite {

schedule binary_swap(std::span<const int> order, std::int64_t pixels) {
    const int n = static_cast<int>(order.size());
    if (n < 1 || (n & (n - 1)) != 0)
        throw error("binary swap needs a power-of-two group, got " + std::to_string(n) + " nodes (use direct send)");
    std::vector<int> pos(static_cast<std::size_t>(n));
    for (int i = 0; i < n; ++i) pos[static_cast<std::size_t>(order[static_cast<std::size_t>(i)])] = i;

    schedule s;
    s.kind = strategy::binary_swap;
    s.pixels = pixels;
    s.ranks.resize(static_cast<std::size_t>(n));
    for (int rank = 0; rank < n; ++rank) {
        rank_plan& plan = s.ranks[static_cast<std::size_t>(rank)];
        pixel_span span{0, pixels};
        for (int bit = 1; bit < n; bit <<= 1) {
            const int partner = rank ^ bit;
            const std::int64_t mid = span.begin + span.size() / 2;
            const pixel_span lower{span.begin, mid}, upper{mid, span.end};
            const bool keep_lower = (rank & bit) == 0;
            const pixel_span keep = keep_lower ? lower : upper, give = keep_lower ? upper : lower;
            // The partner's subtree is contiguous in visibility order, so one comparison places it.
            const side where = pos[static_cast<std::size_t>(partner)] < pos[static_cast<std::size_t>(rank)] ? side::front : side::back;
            plan.rounds.push_back({{{partner, give}}, {{partner, keep, where}}});
            span = keep;
        }
        plan.owned = span;
    }
    return s;
}

}  // namespace tvvr::composite
