// The data blocks of VTK XML files (inline `binary` and `appended`, raw or base64): a header of
// UInt32 or UInt64 integers, then the bytes, optionally in vtkZLibDataCompressor blocks.
//   uncompressed: [nbytes] data
//   compressed:   [nblocks][block size][last block size, 0 = full][compressed size]*nblocks, then
//                 the zlib streams one after the other
// In base64, VTK encodes the header and the data separately (each padded), so the header is
// decoded from its own characters first. Hand-written (VTK's own reader is not a library a
// renderer links for this), so it is fuzzed: fuzz/fuzz_vtk_blocks.cpp.
#pragma once

#include <cstddef>
#include <cstdint>
#include <functional>
#include <span>
#include <string>
#include <vector>

namespace tvvr {

struct vtk_block_layout {
    bool base64 = false;
    bool zlib = false;
    int header_bytes = 4;   // UInt32 or UInt64
    bool big_endian = false;  // of the header integers (the data are swapped later, with the voxels)
};

// Decodes one block into exactly `expected` bytes (file byte order). Throws tvvr::error naming
// `name` when the block is malformed, does not inflate, or holds another size than `expected`.
// Safe on arbitrary input; allocates at most `expected` bytes plus the input's size.
std::vector<std::byte> decode_vtk_block(std::span<const std::byte> in, const vtk_block_layout& layout,
                                        std::uint64_t expected, const std::string& name);

// The length in the file of the block that starts a region of `available` bytes (header plus
// data; base64 characters for base64), from its header alone. `prefix(n)` returns the first n
// bytes of the region (n <= available). Checks the sizes the header claims against `expected`
// and `available`, so a truncated or inconsistent block is named at open, before any read.
std::uint64_t vtk_block_length(const std::function<std::vector<std::byte>(std::uint64_t)>& prefix,
                               std::uint64_t available, const vtk_block_layout& layout, std::uint64_t expected,
                               const std::string& name);

// Standard base64 (RFC 4648), whitespace skipped; stops after `max_out` bytes. Throws on a
// character outside the alphabet.
std::vector<std::byte> base64_decode(std::span<const std::byte> in, std::uint64_t max_out, const std::string& name,
                                     std::size_t* consumed = nullptr);

}  // namespace tvvr
