// libFuzzer target: parse_legacy_vtk on arbitrary bytes (as the whole file) gives arrays that
// lie inside the file, or throws tvvr::error; nothing else.
#include <algorithm>
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <vector>

#include "common/error.hpp"
#include "volume/legacy_vtk.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
    auto read = [&](std::uint64_t off, std::uint64_t n) {
        std::vector<std::byte> b;
        if (off < size) {
            const auto take = std::min<std::uint64_t>(n, size - off);
            b.assign(reinterpret_cast<const std::byte*>(data) + off, reinterpret_cast<const std::byte*>(data) + off + take);
        }
        return b;
    };
    try {
        const tvvr::legacy_vtk_layout l = tvvr::parse_legacy_vtk(read, size, "fuzz.vtk");
        if (l.dims.x < 1 || l.dims.y < 1 || l.dims.z < 1 || l.arrays.empty()) std::abort();
        for (const auto& a : l.arrays)
            if (a.offset + a.length > size || a.components < 1) std::abort();
    } catch (const tvvr::error&) {
    }
    return 0;
}
