// Strategy choice, span packing and the blend of a received span.
#include "composite/schedule.hpp"

#include <algorithm>

#include "common/error.hpp"
#include "composite/binary_swap.hpp"
#include "composite/blend.hpp"
#include "composite/direct_send.hpp"

namespace tvvr::composite {

strategy resolve(strategy s, int group_size) {
    if (s != strategy::automatic) return s;
    return group_size > 0 && (group_size & (group_size - 1)) == 0 ? strategy::binary_swap : strategy::direct_send;
}

std::uint64_t schedule::bytes_sent() const {
    std::uint64_t b = 0;
    for (const auto& r : ranks)
        for (const auto& round : r.rounds)
            for (const auto& s : round.sends) b += static_cast<std::uint64_t>(s.span.size()) * 4 * sizeof(float);
    return b;
}

schedule make_schedule(strategy kind, std::span<const int> order, std::int64_t pixels) {
    switch (resolve(kind, static_cast<int>(order.size()))) {
        case strategy::binary_swap: return binary_swap(order, pixels);
        case strategy::direct_send:
        case strategy::automatic: break;
    }
    return direct_send(order, pixels);
}

namespace {
void check(const tvvr::image& buffer, pixel_span span) {
    if (span.begin < 0 || span.end < span.begin || static_cast<std::size_t>(span.end) > buffer.pixels())
        throw error("pixel span outside the frame");
}
}  // namespace

std::vector<float> pack(const tvvr::image& buffer, pixel_span span) {
    check(buffer, span);
    const auto b = buffer.rgba.begin() + 4 * span.begin;
    return std::vector<float>(b, b + 4 * span.size());
}

void blend_received(tvvr::image& buffer, const receive_step& step, std::span<const float> payload) {
    check(buffer, step.span);
    if (payload.size() != static_cast<std::size_t>(4 * step.span.size()))
        throw error("compositing: a received piece has the wrong size");
    std::span<float> mine(buffer.rgba.data() + 4 * step.span.begin, payload.size());
    if (step.where == side::front)
        blend_over(payload, mine);
    else
        blend_under(mine, payload);
}

}  // namespace tvvr::composite
