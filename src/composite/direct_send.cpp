// Direct send: every rank owns one span of the frame and receives everyone's piece of it.
#include "composite/direct_send.hpp"

#include "common/error.hpp"

namespace tvvr::composite {

schedule direct_send(std::span<const int> order, std::int64_t pixels) {
    const int n = static_cast<int>(order.size());
    if (n < 1) throw error("direct send needs at least one node");
    auto span_of = [&](int r) { return pixel_span{pixels * r / n, pixels * (r + 1) / n}; };
    std::vector<int> pos(static_cast<std::size_t>(n));
    for (int i = 0; i < n; ++i) pos[static_cast<std::size_t>(order[static_cast<std::size_t>(i)])] = i;

    schedule s;
    s.kind = strategy::direct_send;
    s.pixels = pixels;
    s.ranks.resize(static_cast<std::size_t>(n));
    for (int rank = 0; rank < n; ++rank) {
        rank_plan& plan = s.ranks[static_cast<std::size_t>(rank)];
        plan.owned = span_of(rank);
        if (n == 1) break;
        round_plan round;
        for (int to = 0; to < n; ++to)
            if (to != rank && span_of(to).size() > 0) round.sends.push_back({to, span_of(to)});
        // Outward from the rank's own layer keeps what it holds contiguous in visibility order,
        // so each piece is simply over (nearer) or under (farther) the accumulated layers.
        const int me = pos[static_cast<std::size_t>(rank)];
        if (plan.owned.size() > 0) {
            for (int p = me - 1; p >= 0; --p) round.receives.push_back({order[static_cast<std::size_t>(p)], plan.owned, side::front});
            for (int p = me + 1; p < n; ++p) round.receives.push_back({order[static_cast<std::size_t>(p)], plan.owned, side::back});
        }
        plan.rounds.push_back(std::move(round));
    }
    return s;
}

}  // namespace tvvr::composite
