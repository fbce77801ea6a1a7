// libFuzzer target: the .vti reader (describe_vti: the XML scan up to the appended data, pugixml,
// the attribute checks, the byte range of the chosen array) on arbitrary bytes as the whole file,
// then the decoder of the step it describes. A file that is accepted must describe a step that
// lies inside it and decodes to exactly its voxels' bytes, or the decoder throws tvvr::error;
// a refused file throws tvvr::error; nothing else. The input is a memfd, read through its
// /proc/self/fd path, as the reader reads any file.
#include <sys/mman.h>
#include <unistd.h>

#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <span>
#include <string>
#include <variant>
#include <vector>

#include "common/error.hpp"
#include "volume/reader.hpp"

namespace {

// Decoding allocates the step's bytes: a small file may claim gigabytes (zlib blocks, a large
// extent) legitimately, which is the I/O manager's and the memory check's concern, not the parser's.
constexpr std::uint64_t max_decoded = std::uint64_t{64} << 20;

int input_fd() {
    static const int fd = memfd_create("fuzz.vti", 0);
    if (fd < 0) std::abort();
    return fd;
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
    const int fd = input_fd();
    if (ftruncate(fd, 0) != 0 || pwrite(fd, data, size, 0) != static_cast<ssize_t>(size)) std::abort();
    const std::string path = "/proc/self/fd/" + std::to_string(fd);
    try {
        const tvvr::described d = tvvr::describe_vti(path, {});
        const tvvr::step_file& f = d.file;
        if (d.dims.x < 1 || d.dims.y < 1 || d.dims.z < 1 || f.components < 1) std::abort();
        if (f.offset > size || f.length > size - f.offset) std::abort();
        const std::uint64_t bytes = static_cast<std::uint64_t>(d.dims.count()) * static_cast<std::uint64_t>(f.components) *
                                    tvvr::scalar_size(f.stored);
        if (bytes > max_decoded) return 0;
        std::vector<std::byte> in(reinterpret_cast<const std::byte*>(data) + f.offset,
                                  reinterpret_cast<const std::byte*>(data) + f.offset + f.length);
        std::vector<std::byte> out;
        if (const auto* b = std::get_if<tvvr::vtk_block>(&f.enc)) out = b->decode(std::move(in), f, bytes);
        else if (const auto* a = std::get_if<tvvr::ascii_text>(&f.enc)) out = a->decode(std::move(in), f, bytes);
        else std::abort();  // a .vti step is a data block or ASCII text
        if (out.size() != bytes) std::abort();
    } catch (const tvvr::error&) {
    }
    return 0;
}
