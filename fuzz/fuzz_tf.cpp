// libFuzzer target: the ParaView colour-map loader on arbitrary bytes either gives a transfer
// function whose table is finite premultiplied RGBA in [0, 1], or throws tvvr::error.
#include <unistd.h>

#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <string>

#include "common/error.hpp"
#include "render/transfer_function.hpp"

namespace {

// The loader reads a file; one per process, rewritten for every input.
const std::string& input_path() {
    static const std::string path = [] {
        char name[] = "/tmp/tvvr-fuzz-tf-XXXXXX";
        const int fd = mkstemp(name);
        if (fd < 0) std::abort();
        close(fd);
        return std::string(name);
    }();
    return path;
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
    const std::string& path = input_path();
    std::FILE* f = std::fopen(path.c_str(), "wb");
    if (!f) std::abort();
    if (size > 0 && std::fwrite(data, 1, size, f) != size) std::abort();
    std::fclose(f);
    // Two ranges: an ordinary one and a tiny one, which stretches the normalized x values.
    for (const tvvr::value_range range : {tvvr::value_range{0.0, 1.0}, tvvr::value_range{-1e-300, 1e-300}}) {
        try {
            const auto tf = tvvr::render::load_transfer_function(path, range);
            const auto table = tvvr::render::make_table(tf, 0.5, 64);
            for (const auto& e : table.entries) {
                for (float c : e)
                    if (!(c >= 0.0f && c <= 1.0f)) std::abort();  // NaN, infinity, out of range
                for (int i = 0; i < 3; ++i)
                    if (e[static_cast<std::size_t>(i)] > e[3] * 1.0001f + 1e-6f) std::abort();  // not premultiplied
            }
        } catch (const tvvr::error&) {
            // the expected way to refuse
        }
    }
    return 0;
}
