// libFuzzer target: parse_bov_header on arbitrary text accepts it with a header whose fields
// hold together, or throws tvvr::error; nothing else.
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <string_view>

#include "common/error.hpp"
#include "volume/bov.hpp"
#include "volume/nrrd.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
    const std::string_view text(reinterpret_cast<const char*>(data), size);
    try {
        const tvvr::bov_header h = tvvr::parse_bov_header(text, "fuzz.bov");
        if (h.dims.x < 1 || h.dims.y < 1 || h.dims.z < 1) std::abort();
        if (h.components < 1 || h.data_file.empty()) std::abort();
        if (static_cast<std::uint64_t>(h.dims.count()) * tvvr::scalar_size(h.type) > tvvr::max_step_bytes) std::abort();
        for (double s : h.spacing())
            if (!(s == s)) std::abort();
    } catch (const tvvr::error&) {
    }
    return 0;
}
