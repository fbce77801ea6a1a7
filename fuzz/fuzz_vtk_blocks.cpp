// libFuzzer target: the .vti data-block decoder on arbitrary bytes, for each layout (raw or
// base64, plain or zlib, UInt32 or UInt64, both byte orders; the first input byte picks it and
// the expected size), gives exactly the expected bytes or throws tvvr::error; and the length
// computed from the header at open never exceeds what is there.
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <span>
#include <vector>

#include "common/error.hpp"
#include "volume/vtk_blocks.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
    if (size < 2) return 0;
    const std::uint8_t sel = data[0], want = data[1];
    tvvr::vtk_block_layout l;
    l.base64 = sel & 1;
    l.zlib = sel & 2;
    l.header_bytes = (sel & 4) ? 8 : 4;
    l.big_endian = sel & 8;
    const std::uint64_t expected = static_cast<std::uint64_t>(want) * ((sel >> 4) + 1);
    const std::span<const std::byte> in(reinterpret_cast<const std::byte*>(data) + 2, size - 2);
    try {
        const auto out = tvvr::decode_vtk_block(in, l, expected, "fuzz.vti");
        if (out.size() != expected) std::abort();
    } catch (const tvvr::error&) {
    }
    try {
        auto prefix = [&](std::uint64_t n) {
            if (n > in.size()) std::abort();  // must never ask past `available`
            return std::vector<std::byte>(in.begin(), in.begin() + static_cast<std::ptrdiff_t>(n));
        };
        const auto len = tvvr::vtk_block_length(prefix, in.size(), l, expected, "fuzz.vti");
        if (len > in.size()) std::abort();
    } catch (const tvvr::error&) {
    }
    return 0;
}
