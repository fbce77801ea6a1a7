// VTK XML data blocks; see vtk_blocks.hpp for the layout.
#include "volume/vtk_blocks.hpp"

#include <zlib.h>

#include <algorithm>
#include <cstring>
#include <optional>

#include "common/checked.hpp"
#include "common/error.hpp"
#include "volume/series.hpp"

namespace tvvr {
namespace {

int b64_value(unsigned char c) {
    if (c >= 'A' && c <= 'Z') return c - 'A';
    if (c >= 'a' && c <= 'z') return c - 'a' + 26;
    if (c >= '0' && c <= '9') return c - '0' + 52;
    if (c == '+') return 62;
    if (c == '/') return 63;
    return -1;
}

bool space(unsigned char c) { return c == ' ' || c == '\n' || c == '\r' || c == '\t'; }

std::uint64_t header_int(std::span<const std::byte> h, std::size_t i, const vtk_block_layout& l) {
    const auto n = static_cast<std::size_t>(l.header_bytes);
    std::uint64_t v = 0;
    for (std::size_t b = 0; b < n; ++b) {
        const auto byte = static_cast<std::uint64_t>(h[i * n + (l.big_endian ? b : n - 1 - b)]);
        v = (v << 8) | byte;
    }
    return v;
}

}  // namespace

std::vector<std::byte> base64_decode(std::span<const std::byte> in, std::uint64_t max_out, const std::string& name,
                                     std::size_t* consumed) {
    std::vector<std::byte> out;
    out.reserve(static_cast<std::size_t>(std::min<std::uint64_t>(max_out, in.size() / 4 * 3 + 3)));
    std::uint32_t acc = 0;
    int bits = 0;
    std::size_t i = 0;
    bool padded = false;
    for (; i < in.size() && out.size() < max_out; ++i) {
        const auto c = static_cast<unsigned char>(in[i]);
        if (space(c)) continue;
        if (c == '=') {  // padding ends a quantum; VTK may start a new one right after
            padded = true;
            acc = 0;
            bits = 0;
            continue;
        }
        const int v = b64_value(c);
        if (v < 0) throw error(name + ": base64 data hold the character " + std::to_string(c) + " at byte " + std::to_string(i));
        padded = false;
        acc = (acc << 6) | static_cast<std::uint32_t>(v);
        bits += 6;
        if (bits >= 8) {
            bits -= 8;
            out.push_back(static_cast<std::byte>((acc >> bits) & 0xFF));
        }
    }
    // Skip the padding of the last quantum read, so that a following encoding starts clean.
    while (i < in.size() && (static_cast<unsigned char>(in[i]) == '=' || space(static_cast<unsigned char>(in[i])))) ++i;
    (void)padded;
    if (consumed) *consumed = i;
    return out;
}

std::uint64_t vtk_block_length(const std::function<std::vector<std::byte>(std::uint64_t)>& prefix,
                               std::uint64_t available, const vtk_block_layout& l, std::uint64_t expected,
                               const std::string& name) {
    if (l.header_bytes != 4 && l.header_bytes != 8) throw error(name + ": header integers must be UInt32 or UInt64");
    const auto hb = static_cast<std::uint64_t>(l.header_bytes);
    auto chars = [&](std::uint64_t bytes) { return l.base64 ? (bytes + 2) / 3 * 4 : bytes; };
    auto header = [&](std::uint64_t count) {
        const std::uint64_t n = chars(count * hb);
        if (n > available)
            throw error(name + ": a data block's header needs " + std::to_string(n) + " bytes, the data hold " +
                        std::to_string(available));
        const auto p = prefix(n);
        std::vector<std::byte> head = l.base64 ? base64_decode(p, count * hb, name) : p;
        if (head.size() < count * hb) throw error(name + ": a data block ends inside its header");
        return head;
    };
    std::uint64_t count = 1, payload = 0;
    if (l.zlib) {
        const std::uint64_t blocks = header_int(header(1), 0, l);
        if (blocks > available / hb)
            throw error(name + ": a compressed data block claims " + std::to_string(blocks) + " blocks, more than its " +
                        std::to_string(available) + " bytes can hold");
        count = 3 + blocks;
        const auto head = header(count);
        const std::uint64_t block_size = header_int(head, 1, l), last = header_int(head, 2, l);
        std::optional<std::uint64_t> total = 0;
        if (blocks > 0) {
            total = checked_mul(blocks - 1, block_size);
            if (total) total = checked_add(*total, last == 0 ? block_size : last);
        }
        if (!total || *total != expected)
            throw error(name + ": compressed data blocks hold " + (total ? std::to_string(*total) : std::string("too many")) +
                        " bytes, the array needs " + std::to_string(expected));
        for (std::uint64_t b = 0; b < blocks; ++b) {
            const auto t = checked_add(payload, header_int(head, static_cast<std::size_t>(3 + b), l));
            if (!t) throw error(name + ": a compressed data block's sizes overflow");
            payload = *t;
        }
    } else {
        payload = header_int(header(1), 0, l);
        if (payload != expected)
            throw error(name + ": a data block holds " + std::to_string(payload) + " bytes, the array needs " +
                        std::to_string(expected));
        // VTK encodes an uncompressed header and its data as one base64 stream (no padding
        // after the header); a writer that pads the header encodes them apart.
        if (l.base64) {
            const auto p = prefix(chars(hb));
            const bool apart = !p.empty() && p.back() == std::byte{'='};
            const std::uint64_t length = apart ? chars(hb) + chars(payload) : chars(hb + payload);
            if (length > available)
                throw error(name + ": a data block needs " + std::to_string(length) + " bytes, the file holds " +
                            std::to_string(available) + " (truncated?)");
            return length;
        }
    }
    const std::uint64_t length = chars(count * hb) + chars(payload);
    if (length > available)
        throw error(name + ": a data block needs " + std::to_string(length) + " bytes, the file holds " +
                    std::to_string(available) + " (truncated?)");
    return length;
}

std::vector<std::byte> decode_vtk_block(std::span<const std::byte> in, const vtk_block_layout& l,
                                        std::uint64_t expected, const std::string& name) {
    if (l.header_bytes != 4 && l.header_bytes != 8) throw error(name + ": header integers must be UInt32 or UInt64");
    const auto hb = static_cast<std::uint64_t>(l.header_bytes);
    // The header: one integer, or three plus one per block. In base64 it is its own encoding.
    std::vector<std::byte> head;
    std::span<const std::byte> rest;
    std::vector<std::byte> decoded_rest;
    auto take_header = [&](std::uint64_t count) {
        if (l.base64) {
            std::size_t used = 0;
            head = base64_decode(in, count * hb, name, &used);
            // VTK's quantum ends on a multiple of 4 characters; a header that is not a multiple
            // of 3 bytes ends in '=' padding, consumed above.
            rest = in.subspan(used);
        } else {
            if (in.size() < count * hb) head.clear();
            else {
                head.assign(in.begin(), in.begin() + static_cast<std::ptrdiff_t>(count * hb));
                rest = in.subspan(count * hb);
            }
        }
        if (head.size() < count * hb)
            throw error(name + ": a data block ends inside its header (" + std::to_string(head.size()) + " of " +
                        std::to_string(count * hb) + " bytes)");
    };
    if (!l.zlib && l.base64) {
        // One stream for header and data, or two with padding between: the decoder restarts
        // its quantum at '=' either way.
        std::vector<std::byte> all = base64_decode(in, hb + expected, name);
        if (all.size() < hb) throw error(name + ": a data block ends inside its header");
        const std::uint64_t n = header_int(all, 0, l);
        if (n != expected)
            throw error(name + ": a data block holds " + std::to_string(n) + " bytes, the array needs " + std::to_string(expected));
        if (all.size() != hb + expected)
            throw error(name + ": a data block ends after " + std::to_string(all.size() - hb) + " of its " +
                        std::to_string(expected) + " bytes");
        all.erase(all.begin(), all.begin() + static_cast<std::ptrdiff_t>(hb));
        return all;
    }
    if (!l.zlib) {
        take_header(1);
        const std::uint64_t n = header_int(head, 0, l);
        if (n != expected)
            throw error(name + ": a data block holds " + std::to_string(n) + " bytes, the array needs " + std::to_string(expected));
        std::vector<std::byte> out;
        if (l.base64) {
            out = base64_decode(rest, expected, name);
        } else {
            const auto take = std::min<std::uint64_t>(rest.size(), expected);
            out.assign(rest.begin(), rest.begin() + static_cast<std::ptrdiff_t>(take));
        }
        if (out.size() != expected)
            throw error(name + ": a data block ends after " + std::to_string(out.size()) + " of its " + std::to_string(expected) + " bytes");
        return out;
    }
    // Compressed: the first integer says how many more follow.
    std::vector<std::byte> first;
    {
        // Read just the block count, then the whole header again with its true length.
        if (l.base64) first = base64_decode(in, hb, name);
        else first.assign(in.begin(), in.begin() + static_cast<std::ptrdiff_t>(std::min<std::uint64_t>(in.size(), hb)));
        if (first.size() < hb) throw error(name + ": a compressed data block ends inside its header");
    }
    const std::uint64_t blocks = header_int(first, 0, l);
    // Each block needs a header integer and at least a few bytes: bound the count by the input.
    if (blocks > in.size() / hb + 1 || blocks > (std::uint64_t{1} << 32))
        throw error(name + ": a compressed data block claims " + std::to_string(blocks) + " blocks, more than its " +
                    std::to_string(in.size()) + " bytes can hold");
    take_header(3 + blocks);
    const std::uint64_t block_size = header_int(head, 1, l);
    const std::uint64_t last_size = header_int(head, 2, l);
    std::uint64_t total = 0;
    if (blocks > 0) {
        const auto full = checked_mul(blocks - 1, block_size);
        const auto t = full ? checked_add(*full, last_size == 0 ? block_size : last_size) : std::nullopt;
        if (!t) throw error(name + ": a compressed data block's sizes overflow");
        total = *t;
    }
    if (total != expected)
        throw error(name + ": compressed data blocks hold " + std::to_string(total) + " bytes, the array needs " +
                    std::to_string(expected));
    std::uint64_t compressed_total = 0;
    for (std::uint64_t b = 0; b < blocks; ++b) {
        const auto t = checked_add(compressed_total, header_int(head, static_cast<std::size_t>(3 + b), l));
        if (!t) throw error(name + ": a compressed data block's sizes overflow");
        compressed_total = *t;
    }
    std::span<const std::byte> packed = rest;
    if (l.base64) {
        decoded_rest = base64_decode(rest, compressed_total, name);
        packed = decoded_rest;
    }
    if (packed.size() < compressed_total)
        throw error(name + ": compressed data blocks need " + std::to_string(compressed_total) + " bytes, the file holds " +
                    std::to_string(packed.size()));
    std::vector<std::byte> out(expected);
    std::uint64_t in_pos = 0, out_pos = 0;
    for (std::uint64_t b = 0; b < blocks; ++b) {
        const std::uint64_t csize = header_int(head, static_cast<std::size_t>(3 + b), l);
        const std::uint64_t usize = (b + 1 == blocks && last_size != 0) ? last_size : block_size;
        uLongf got = static_cast<uLongf>(usize);
        const int rc = uncompress(reinterpret_cast<Bytef*>(out.data() + out_pos), &got,
                                  reinterpret_cast<const Bytef*>(packed.data() + in_pos), static_cast<uLong>(csize));
        if (rc != Z_OK || got != usize)
            throw error(name + ": compressed block " + std::to_string(b) + " of " + std::to_string(blocks) +
                        (rc == Z_OK ? " inflates to " + std::to_string(got) + " bytes, its header says " + std::to_string(usize)
                                    : std::string(" does not inflate (") + (rc == Z_BUF_ERROR ? "larger than its header says"
                                                                                            : "corrupt") + ")"));
        in_pos += csize;
        out_pos += usize;
    }
    return out;
}

std::string vtk_block::name() const {
    return zlib ? (base64 ? "VTK zlib blocks, base64" : "VTK zlib blocks") : (base64 ? "VTK base64" : "VTK raw block");
}

std::vector<std::byte> vtk_block::decode(std::vector<std::byte> in, const step_file& f, std::uint64_t bytes) const {
    return decode_vtk_block(in, vtk_block_layout{base64, zlib, header_bytes, f.big_endian}, bytes, f.data.string());
}

}  // namespace tvvr
