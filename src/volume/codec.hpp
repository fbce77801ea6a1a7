// The codecs of a compressed bricked store: zfp fixed rate and fixed accuracy (lossy) and a
// lossless one (blosc with byte shuffle); parsing --compress, encoding a brick, decoding it.
#pragma once

#include <cstddef>
#include <cstdint>
#include <span>
#include <string>
#include <string_view>
#include <variant>
#include <vector>

#include "volume/box.hpp"
#include "volume/scalar.hpp"

namespace tvvr {

// Bricks stored as the voxels themselves (a store written without --compress).
struct uncompressed {
    bool operator==(const uncompressed&) const = default;
};
// zfp's fixed-rate mode: every block of 4x4x4 values takes the same number of bits, so a
// brick's size follows from its box alone. `rate` is bits per value (zfp's rate, as set).
struct zfp_rate {
    double rate = 0;
    bool operator==(const zfp_rate&) const = default;
};
// zfp's fixed-accuracy mode: every decoded value lies within `tolerance` of the stored one.
struct zfp_accuracy {
    double tolerance = 0;
    bool operator==(const zfp_accuracy&) const = default;
};
// Exact: blosc over the voxels' bytes shuffled by significance, with its zstd compressor at
// level 5 (docs/formats.md has the measurement: the smallest of the candidates on every synth
// type, decoded at 1.3-2.2 GB/s; zstd alone is 10 % larger on floats and no faster).
struct lossless {
    bool operator==(const lossless&) const = default;
};
inline constexpr const char* lossless_compressor = "zstd";  // blosc's name for it
inline constexpr int lossless_level = 5;
using brick_codec = std::variant<uncompressed, zfp_rate, zfp_accuracy, lossless>;

inline bool is_compressed(const brick_codec& c) { return !std::holds_alternative<uncompressed>(c); }

// Parses --compress's text: zfp:rate=R (0 < R <= 64 bits per value), zfp:accuracy=E (E > 0,
// finite) or lossless. Throws tvvr::usage_error naming the option and the accepted forms.
brick_codec parse_codec(std::string_view text);
// The text parse_codec reads back: "zfp:rate=8", "zfp:accuracy=0.001", "lossless", "none".
std::string codec_text(const brick_codec& c);
// What a decoded voxel may differ by, for tvvr info: "exact", "8 bits per value (zfp fixed
// rate; the error depends on the data)", "max abs error <= 0.001 (zfp fixed accuracy)".
std::string codec_error_bound(const brick_codec& c);

// Throws tvvr::error unless `c` can store voxels of type `t` (zfp: float and double only).
void check_codec_fits(const brick_codec& c, scalar_type t);

// The voxels of a brick (box.count() values of type t, x fastest, native byte order), encoded.
// Throws tvvr::error when the codec fails (it names the codec).
std::vector<std::byte> encode_brick(const brick_codec& c, std::span<const std::byte> voxels, scalar_type t, const box3& box);

// Decodes `stored` (what encode_brick made for the same codec, type and box) into `out`, which
// holds exactly box.count() * scalar_size(t) bytes. Any thread; touches only its arguments.
// Throws tvvr::error with the problem (the caller adds the file and brick) when `stored` is
// not such a brick: a wrong size, a header that does not fit, a codec that refuses it.
void decode_brick(const brick_codec& c, std::span<const std::byte> stored, scalar_type t, const box3& box,
                  std::span<std::byte> out);

// The size zfp's fixed-rate mode gives a brick of `box` (the same for every step).
std::uint64_t zfp_rate_bytes(double rate, scalar_type t, const box3& box);

// A 32-bit check of a stored brick (CRC-32, zlib's), kept in the index for each compressed
// brick: zfp's fixed-rate bits decode to some values whatever they are, so a corrupt brick is
// caught only by this.
std::uint32_t brick_checksum(std::span<const std::byte> stored);

}  // namespace tvvr
