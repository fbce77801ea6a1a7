// NRRD headers (attached .nrrd and detached .nhdr): parsing from text, reading from a file, writing.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <optional>
#include <span>
#include <string>
#include <string_view>

#include "common/value_range.hpp"
#include "volume/box.hpp"
#include "volume/header_lines.hpp"
#include "volume/scalar.hpp"

namespace tvvr {

// How a NRRD file's voxel bytes lie on disk (the encodings of every format are series.hpp's
// step_encoding).
enum class nrrd_encoding : std::uint8_t { raw, gzip };

// A header (up to its blank line, or a whole detached header) longer than this is refused,
// never cut: the fields past a cut would be lost without a word (the limit every text header
// has, header_lines.hpp; max_step_bytes is there too).
inline constexpr std::size_t max_nrrd_header_bytes = max_header_bytes;

// What a NRRD header says about its data, after validation.
struct nrrd_header {
    dims3 dims;
    scalar_type type = scalar_type::u8;
    nrrd_encoding enc = nrrd_encoding::raw;
    bool big_endian = false;
    std::array<double, 3> spacing{1.0, 1.0, 1.0};  // from `spacings` or the norms of `space directions`
    std::optional<double> min, max;
    std::string data_file;          // as written after `data file:`; empty for an attached header
    std::int64_t byte_skip = 0;     // -1: the data are the last bytes of the file (raw only)
    std::int64_t line_skip = 0;     // lines of the data file skipped before byte_skip
    std::size_t header_bytes = 0;   // attached: where the data start (just past the blank line)
    std::size_t text_end = 0;       // where the header's text ends: past its blank line or last field
    bool blank_line = false;        // a blank line ended the header
    // dimension 4: the last axis is time (its size is the step count).
    int dimension = 3;
    std::int64_t time_steps = 1;
    bool time_kind = false;          // `kinds` names the last axis `time`
    std::optional<double> time_spacing;  // the last of `spacings`, when finite
    double time_origin = 0;
    std::array<double, 3> origin{0.0, 0.0, 0.0};  // `space origin`
    std::uint64_t voxel_bytes() const;  // of one step: dims.count() * scalar_size(type), checked at parse time
};

// Parses a header held in `text` (the whole header; anything past the first blank line is
// ignored) with the shared header rules (header_lines.hpp: the 1 MiB limit, byte-order marks,
// a field given twice, checked integers). `name` is used only in error messages. Throws
// tvvr::error naming `name` and the field for anything malformed or unsupported. Safe on
// arbitrary input (fuzzable).
nrrd_header parse_nrrd_header(std::string_view text, const std::string& name);

// Reads and parses the header at the start of `path` (at most max_nrrd_header_bytes of text).
nrrd_header read_nrrd_header(const std::filesystem::path& path);

// How write_nrrd lays out a file.
struct nrrd_write_options {
    nrrd_encoding enc = nrrd_encoding::raw;
    bool big_endian = false;   // byte-swap the voxels on the way out
    bool detached = false;     // write `path` (.nhdr) plus a data file next to it (.raw or .raw.gz)
    std::optional<value_range> range;  // written as min/max
    std::array<double, 3> spacing{1.0, 1.0, 1.0};
};

// Writes `voxels` (native endian, x fastest, dims.count() * scalar_size(type) bytes) as NRRD.
// Throws tvvr::error on a size mismatch or an I/O failure, naming the file.
void write_nrrd(const std::filesystem::path& path, dims3 dims, scalar_type type,
                std::span<const std::byte> voxels, const nrrd_write_options& opts = {});

// Reverses the bytes of every `size`-byte element of `bytes` in place (size 1: nothing).
void byte_swap(std::span<std::byte> bytes, std::size_t size);

// Inflates a gzip or zlib stream into exactly `out.size()` bytes after skipping `skip`
// decompressed bytes, as gzip -d does: each member's CRC32 and length (a zlib stream's Adler-32)
// are checked and members that follow one another are concatenated. Throws tvvr::error naming
// `name` when the stream is corrupt, short, inflates to more than skip + out.size() bytes, or
// has bytes after its last member.
void gunzip_into(std::span<const std::byte> in, std::uint64_t skip, std::span<std::byte> out,
                 const std::string& name);

}  // namespace tvvr
