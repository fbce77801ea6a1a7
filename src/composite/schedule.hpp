// A compositing strategy as data: per rank, rounds of span sends and receives, and the span it owns.
#pragma once

#include <cstdint>
#include <span>
#include <vector>

#include "common/image.hpp"
#include "common/names.hpp"

namespace tvvr::composite {

enum class strategy { automatic, binary_swap, direct_send };
inline constexpr enum_name<strategy> strategy_names[] = {
    {strategy::automatic, "auto"}, {strategy::binary_swap, "binary-swap"}, {strategy::direct_send, "direct-send"}};

// automatic: binary swap for a power-of-two group, direct send otherwise.
strategy resolve(strategy s, int group_size);

// Pixels [begin, end) of the frame in row-major order; the payload of a span is 4 floats per pixel.
struct pixel_span {
    std::int64_t begin = 0, end = 0;
    std::int64_t size() const { return end - begin; }
    friend bool operator==(const pixel_span&, const pixel_span&) = default;
};

// Where a received layer lies relative to what the receiving rank holds for that span.
enum class side { front, back };

struct send_step {
    int to;
    pixel_span span;
};
struct receive_step {
    int from;
    pixel_span span;
    side where;
};

// One round of one rank. The rank posts all its sends (copies of its buffer over those spans,
// which it never writes again), then blends its receives into its buffer in the listed order:
// the order matters (over is not commutative), so a payload that arrives early waits its turn.
struct round_plan {
    std::vector<send_step> sends;
    std::vector<receive_step> receives;
};

// Ranks are brick ids (a node's rank in its group). After its last round a rank's buffer holds
// the finished frame over `owned`; the owned spans of all ranks tile the frame.
struct rank_plan {
    std::vector<round_plan> rounds;
    pixel_span owned;
};

struct schedule {
    strategy kind = strategy::direct_send;
    std::int64_t pixels = 0;
    std::vector<rank_plan> ranks;
    std::uint64_t bytes_sent() const;  // over all ranks and rounds, 16 bytes per pixel
};

// The schedule of `kind` (automatic resolved) for a group whose bricks are, nearest first,
// `order` (a permutation of 0..n-1 from visibility_order), over a frame of `pixels` pixels.
// Throws tvvr::error for binary swap with a group size that is not a power of two.
schedule make_schedule(strategy kind, std::span<const int> order, std::int64_t pixels);

// The pieces a transport needs, usable without the in-memory executor:
// the payload of a send step, copied out of a rank's partial image, ...
std::vector<float> pack(const tvvr::image& buffer, pixel_span span);
// ... and a received payload blended into the rank's partial image as its step says.
void blend_received(tvvr::image& buffer, const receive_step& step, std::span<const float> payload);

}  // namespace tvvr::composite
