// The synchronous transport: every rank of a group in one thread, for tests and the benchmark.
#pragma once

#include <cstdint>
#include <vector>

#include "common/image.hpp"
#include "composite/schedule.hpp"

namespace tvvr::composite {

// What one composite did: wall time of the exchange and blends, and the bytes that crossed
// between ranks (the final gather to the host is counted apart).
struct exchange_record {
    double seconds = 0;
    std::uint64_t bytes_sent = 0;
    std::vector<std::uint64_t> bytes_sent_by_rank;
    std::uint64_t gather_bytes = 0;
};

// Runs `s` with partials[rank] as each rank's partial image (moved in, all of one frame size),
// round by round: all sends of a round are taken before any of its receives is blended, which is
// what the asynchronous pipeline guarantees too (a send reads spans its rank never writes again).
// Returns the assembled frame (each rank's owned span).
tvvr::image run_in_memory(const schedule& s, std::vector<tvvr::image> partials, exchange_record* record = nullptr);

}  // namespace tvvr::composite
