// Brick codecs: zfp (fixed rate, fixed accuracy) and blosc with shuffle, over one brick's voxels.
#include "volume/codec.hpp"

#include <blosc.h>
#include <zfp.h>
#include <zlib.h>

#include <charconv>
#include <climits>
#include <cmath>
#include <cstring>
#include <memory>

#include "common/error.hpp"
#include "common/format_number.hpp"

namespace tvvr {
namespace {

constexpr const char* accepted_forms = "expected zfp:rate=R (bits per value, 0 < R <= 64), zfp:accuracy=E (E > 0) or lossless";

double parse_positive(std::string_view text, std::string_view whole) {
    double v = 0;
    const auto [end, ec] = std::from_chars(text.data(), text.data() + text.size(), v);
    if (text.empty() || ec != std::errc{} || end != text.data() + text.size() || !std::isfinite(v) || v <= 0)
        throw usage_error("--compress " + std::string(whole) + ": " + accepted_forms);
    return v;
}

// zfp's handles, closed however the call ends.
struct zfp_handles {
    zfp_field* field = nullptr;
    zfp_stream* zfp = nullptr;
    bitstream* stream = nullptr;
    ~zfp_handles() {
        if (stream) stream_close(stream);
        if (zfp) zfp_stream_close(zfp);
        if (field) zfp_field_free(field);
    }
};

zfp_type zfp_type_of(scalar_type t) {
    switch (t) {
        case scalar_type::f32: return zfp_type_float;
        case scalar_type::f64: return zfp_type_double;
        default: return zfp_type_none;
    }
}

// The field and stream of one brick; `data` is the voxels (compress) or the room for them (decompress).
void open_zfp(zfp_handles& h, const brick_codec& c, scalar_type t, const box3& box, void* data) {
    const zfp_type zt = zfp_type_of(t);
    if (zt == zfp_type_none) throw error("zfp compresses float and double voxels, not " + std::string(scalar_name(t)));
    h.field = zfp_field_3d(data, zt, static_cast<std::size_t>(box.extent(0)), static_cast<std::size_t>(box.extent(1)),
                           static_cast<std::size_t>(box.extent(2)));
    h.zfp = zfp_stream_open(nullptr);
    if (!h.field || !h.zfp) throw error("zfp: cannot allocate its stream");
    if (const auto* r = std::get_if<zfp_rate>(&c))
        zfp_stream_set_rate(h.zfp, r->rate, zt, 3, zfp_false);
    else
        zfp_stream_set_accuracy(h.zfp, std::get<zfp_accuracy>(c).tolerance);
}

void check_blosc_size(std::size_t bytes) {
    if (bytes > static_cast<std::size_t>(BLOSC_MAX_BUFFERSIZE))
        throw error("lossless: a brick of " + std::to_string(bytes) + " bytes is larger than blosc's limit of " +
                    std::to_string(BLOSC_MAX_BUFFERSIZE) + "; use more bricks");
}

}  // namespace

brick_codec parse_codec(std::string_view text) {
    if (text == "lossless") return lossless{};
    if (text == "none") return uncompressed{};
    if (text.rfind("zfp:rate=", 0) == 0) {
        const double r = parse_positive(text.substr(9), text);
        if (r > 64) throw usage_error("--compress " + std::string(text) + ": " + accepted_forms);
        return zfp_rate{r};
    }
    if (text.rfind("zfp:accuracy=", 0) == 0) return zfp_accuracy{parse_positive(text.substr(13), text)};
    throw usage_error("--compress " + std::string(text) + ": " + accepted_forms);
}

std::string codec_text(const brick_codec& c) {
    if (std::holds_alternative<uncompressed>(c)) return "none";
    if (std::holds_alternative<lossless>(c)) return "lossless";
    if (const auto* r = std::get_if<zfp_rate>(&c)) return "zfp:rate=" + format_g(r->rate);
    return "zfp:accuracy=" + format_g(std::get<zfp_accuracy>(c).tolerance);
}

std::string codec_error_bound(const brick_codec& c) {
    if (std::holds_alternative<uncompressed>(c) || std::holds_alternative<lossless>(c)) return "exact";
    if (const auto* r = std::get_if<zfp_rate>(&c))
        return format_g(r->rate) + " bits per value (zfp fixed rate: the size is bounded, the error depends on the data)";
    return "max abs error <= " + format_g(std::get<zfp_accuracy>(c).tolerance) + " (zfp fixed accuracy)";
}

void check_codec_fits(const brick_codec& c, scalar_type t) {
    if ((std::holds_alternative<zfp_rate>(c) || std::holds_alternative<zfp_accuracy>(c)) && zfp_type_of(t) == zfp_type_none)
        throw error("--compress " + codec_text(c) + ": zfp compresses float and double voxels, and these are " +
                    std::string(scalar_name(t)) + "; use --compress lossless");
}

std::uint64_t zfp_rate_bytes(double rate, scalar_type t, const box3& box) {
    zfp_handles h;
    open_zfp(h, zfp_rate{rate}, t, box, nullptr);
    // Fixed rate: every block has maxbits bits; the stream is flushed to whole words of the
    // bit stream (stream_word_bits: 8 in Debian's build, 64 in zfp's default one).
    const std::uint64_t word = stream_word_bits;
    const auto blocks = static_cast<std::uint64_t>((box.extent(0) + 3) / 4) * static_cast<std::uint64_t>((box.extent(1) + 3) / 4) *
                        static_cast<std::uint64_t>((box.extent(2) + 3) / 4);
    const std::uint64_t bits = blocks * h.zfp->maxbits;
    return (bits + word - 1) / word * word / 8;
}

std::vector<std::byte> encode_brick(const brick_codec& c, std::span<const std::byte> voxels, scalar_type t, const box3& box) {
    const std::size_t bytes = static_cast<std::size_t>(box.count()) * scalar_size(t);
    if (voxels.size() != bytes)
        throw error("encode_brick: " + std::to_string(voxels.size()) + " bytes for a brick of " + std::to_string(bytes));
    if (std::holds_alternative<uncompressed>(c)) return {voxels.begin(), voxels.end()};
    if (std::holds_alternative<lossless>(c)) {
        check_blosc_size(bytes);
        std::vector<std::byte> out(bytes + BLOSC_MAX_OVERHEAD);
        const int n = blosc_compress_ctx(lossless_level, BLOSC_SHUFFLE, scalar_size(t), bytes, voxels.data(), out.data(), out.size(),
                                         lossless_compressor, 0, 1);
        if (n <= 0) throw error("lossless: blosc could not compress a brick (" + std::to_string(n) + ")");
        out.resize(static_cast<std::size_t>(n));
        return out;
    }
    zfp_handles h;
    // zfp reads the voxels through a non-const pointer; compressing does not write them.
    open_zfp(h, c, t, box, const_cast<std::byte*>(voxels.data()));
    std::vector<std::byte> out(zfp_stream_maximum_size(h.zfp, h.field));
    h.stream = stream_open(out.data(), out.size());
    if (!h.stream) throw error("zfp: cannot open a bit stream");
    zfp_stream_set_bit_stream(h.zfp, h.stream);
    zfp_stream_rewind(h.zfp);
    const std::size_t n = zfp_compress(h.zfp, h.field);
    if (n == 0) throw error("zfp could not compress a brick");
    out.resize(n);
    return out;
}

void decode_brick(const brick_codec& c, std::span<const std::byte> stored, scalar_type t, const box3& box,
                  std::span<std::byte> out) {
    const std::size_t bytes = static_cast<std::size_t>(box.count()) * scalar_size(t);
    if (out.size() != bytes)
        throw std::logic_error("decode_brick: room for " + std::to_string(out.size()) + " bytes, the brick has " + std::to_string(bytes));
    if (std::holds_alternative<uncompressed>(c)) {
        if (stored.size() != bytes)
            throw error(std::to_string(stored.size()) + " bytes stored for a brick of " + std::to_string(bytes));
        std::memcpy(out.data(), stored.data(), bytes);
        return;
    }
    if (std::holds_alternative<lossless>(c)) {
        check_blosc_size(bytes);
        std::size_t nbytes = 0, cbytes = 0, block = 0;
        if (stored.size() < BLOSC_MIN_HEADER_LENGTH) throw error("lossless: " + std::to_string(stored.size()) + " bytes, shorter than a blosc header");
        if (blosc_cbuffer_validate(stored.data(), stored.size(), &nbytes) != 0 || nbytes != bytes)
            throw error("lossless: not a blosc buffer of the brick's " + std::to_string(bytes) + " bytes");
        blosc_cbuffer_sizes(stored.data(), &nbytes, &cbytes, &block);
        if (cbytes != stored.size()) throw error("lossless: blosc says " + std::to_string(cbytes) + " bytes, the index " + std::to_string(stored.size()));
        const int n = blosc_decompress_ctx(stored.data(), out.data(), out.size(), 1);
        if (n < 0 || static_cast<std::size_t>(n) != bytes) throw error("lossless: blosc could not decompress it (" + std::to_string(n) + ")");
        return;
    }
    zfp_handles h;
    open_zfp(h, c, t, box, out.data());
    if (const auto* r = std::get_if<zfp_rate>(&c); r && stored.size() != zfp_rate_bytes(r->rate, t, box))
        throw error("zfp: " + std::to_string(stored.size()) + " bytes, fixed rate " + format_g(r->rate) + " gives this brick " +
                    std::to_string(zfp_rate_bytes(r->rate, t, box)));
    // The caller has checked the bytes against the index's checksum: zfp's decoder trusts its
    // stream (a fixed-accuracy stream cut short is read past its end).
    h.stream = stream_open(const_cast<std::byte*>(stored.data()), stored.size());
    if (!h.stream) throw error("zfp: cannot open a bit stream");
    zfp_stream_set_bit_stream(h.zfp, h.stream);
    zfp_stream_rewind(h.zfp);
    const std::size_t used = zfp_decompress(h.zfp, h.field);
    // Fixed accuracy: a stream shorter than its blocks need reads past its end (zfp does not
    // check); its size must equal what decoding consumed.
    if (used == 0 || used > stored.size()) throw error("zfp: the brick's bits end before its blocks do");
}

std::uint32_t brick_checksum(std::span<const std::byte> stored) {
    uLong crc = crc32(0L, Z_NULL, 0);
    std::size_t at = 0;
    while (at < stored.size()) {
        const std::size_t n = std::min<std::size_t>(stored.size() - at, UINT_MAX);
        crc = crc32(crc, reinterpret_cast<const Bytef*>(stored.data() + at), static_cast<uInt>(n));
        at += n;
    }
    return static_cast<std::uint32_t>(crc);
}

}  // namespace tvvr
