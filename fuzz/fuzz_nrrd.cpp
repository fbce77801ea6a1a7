// libFuzzer target: parse_nrrd_header on arbitrary text either accepts it with a header whose
// fields hold together, or throws tvvr::error; nothing else (no crash, no UB, no other exception).
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <string_view>

#include "common/error.hpp"
#include "volume/nrrd.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
    const std::string_view text(reinterpret_cast<const char*>(data), size);
    try {
        const tvvr::nrrd_header h = tvvr::parse_nrrd_header(text, "fuzz.nhdr");
        // What the readers downstream rely on: positive sizes, a voxel count that was checked,
        // a header end inside the text, positive finite spacings.
        if (h.dims.x < 1 || h.dims.y < 1 || h.dims.z < 1) std::abort();
        if (h.voxel_bytes() > tvvr::max_step_bytes) std::abort();
        if (h.header_bytes > size) std::abort();
        if (h.byte_skip < -1 || h.line_skip < 0) std::abort();
        for (double s : h.spacing)
            if (!(s > 0) || s == __builtin_inf()) std::abort();
    } catch (const tvvr::error&) {
        // the expected way to refuse
    }
    return 0;
}
