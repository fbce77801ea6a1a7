// The in-memory executor: message boxes keyed by (round, from, to), one thread.
#include "composite/in_memory.hpp"

#include <chrono>
#include <map>
#include <tuple>

#include "common/error.hpp"

namespace tvvr::composite {

tvvr::image run_in_memory(const schedule& s, std::vector<tvvr::image> partials, exchange_record* record) {
    const auto start = std::chrono::steady_clock::now();
    const std::size_t n = s.ranks.size();
    if (partials.size() != n) throw error("compositing: one partial image per rank needed");
    for (const auto& p : partials)
        if (static_cast<std::int64_t>(p.pixels()) != s.pixels || p.width != partials.front().width)
            throw error("compositing: partial images differ in size from the schedule");
    exchange_record rec;
    rec.bytes_sent_by_rank.assign(n, 0);
    std::size_t rounds = 0;
    for (const auto& r : s.ranks) rounds = std::max(rounds, r.rounds.size());

    for (std::size_t round = 0; round < rounds; ++round) {
        std::map<std::tuple<int, int>, std::vector<float>> box;  // (from, to) -> payload of this round
        for (std::size_t rank = 0; rank < n; ++rank) {
            if (round >= s.ranks[rank].rounds.size()) continue;
            for (const auto& send : s.ranks[rank].rounds[round].sends) {
                auto payload = pack(partials[rank], send.span);
                rec.bytes_sent_by_rank[rank] += payload.size() * sizeof(float);
                box[{static_cast<int>(rank), send.to}] = std::move(payload);
            }
        }
        for (std::size_t rank = 0; rank < n; ++rank) {
            if (round >= s.ranks[rank].rounds.size()) continue;
            for (const auto& recv : s.ranks[rank].rounds[round].receives) {
                auto it = box.find({recv.from, static_cast<int>(rank)});
                if (it == box.end()) throw error("compositing schedule: a receive has no matching send");
                blend_received(partials[rank], recv, it->second);
            }
        }
    }

    tvvr::image frame(partials.front().width, partials.front().height);
    for (std::size_t rank = 0; rank < n; ++rank) {
        const auto span = s.ranks[rank].owned;
        std::copy(partials[rank].rgba.begin() + 4 * span.begin, partials[rank].rgba.begin() + 4 * span.end,
                  frame.rgba.begin() + 4 * span.begin);
        rec.gather_bytes += static_cast<std::uint64_t>(span.size()) * 4 * sizeof(float);
    }
    for (auto b : rec.bytes_sent_by_rank) rec.bytes_sent += b;
    rec.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    if (record) *record = std::move(rec);
    return frame;
}

}  // namespace tvvr::composite
