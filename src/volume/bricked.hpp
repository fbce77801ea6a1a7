// The bricked store: each step's bricks (ghost layer included) contiguous in one file, with an
// index, so that one node's brick is one read; and the box copy helpers that cut bricks.
#pragma once

#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include "common/value_range.hpp"
#include "volume/box.hpp"
#include "volume/codec.hpp"
#include "volume/decompose.hpp"
#include "volume/scalar.hpp"

namespace tvvr {

// Name of the index file inside a bricked store directory.
inline constexpr const char* bricked_index_name = "bricked.json";
// Every brick starts at a multiple of this in its step file, so O_DIRECT can read it in place.
inline constexpr std::uint64_t bricked_alignment = 4096;

// Where brick i of every step lies in that step's file (the same for all steps).
struct brick_extent {
    box3 box;                 // decomposition::data_box(i): core plus ghost layer
    std::uint64_t offset = 0; // in the step file, a multiple of bricked_alignment
    std::uint64_t length = 0; // box.count() * scalar_size(type) bytes, little endian, x fastest
};

// Where one brick of one step of a compressed store lies in that step's file.
struct stored_brick {
    std::uint64_t offset = 0;  // a multiple of bricked_alignment
    std::uint64_t length = 0;  // the encoded bytes (fixed rate: zfp_rate_bytes, the same for every step)
    std::uint32_t checksum = 0;  // brick_checksum of those bytes (0 for an uncompressed store)
};

struct bricked_layout {
    decomposition decomp;              // decompose(dims, bricks)
    std::vector<brick_extent> bricks;  // indexed by brick id; offset/length: the uncompressed store's
    std::uint64_t step_file_bytes = 0; // size of each step file of the uncompressed store, padding included
    brick_codec codec;                 // how the bricks are stored (uncompressed without --compress)
    // A compressed store: per step, per brick, where its encoded bytes lie (each step's file
    // has its own sizes unless the codec is fixed-rate). Empty for an uncompressed store.
    std::vector<std::vector<stored_brick>> stored;
    // A compressed store's ranges, as its index records them (stores written before they were
    // recorded have none): the least and greatest finite value of the input voxels and of the
    // decoded ones (every brick decoded after encoding, ghost layers included), per step and over
    // all steps. A lossy codec's decoded values lie a little outside the input's range.
    struct step_ranges {
        value_range input, decoded;
    };
    std::vector<step_ranges> ranges;
    std::optional<value_range> decoded_range;


    bool compressed() const { return is_compressed(codec); }
    // Brick `brick` of step `step` in that step's file: the encoded bytes, or the voxels.
    stored_brick where(int step, int brick) const;
    // Bytes of step `step`'s file that hold bricks (padding between them included).
    std::uint64_t step_bytes(int step) const;
};

// The layout of `decompose(dims, n)` for voxels of `type`.
bricked_layout make_bricked_layout(dims3 dims, scalar_type type, int n);

// Copies `box` out of a volume `src` (dims, type, x fastest): box.count()*size bytes, x fastest.
// Throws tvvr::error when the box is not inside the volume or src has the wrong size.
std::vector<std::byte> extract_box(std::span<const std::byte> src, dims3 dims, scalar_type type, const box3& box);
// The same into `out`, which must hold exactly box.count()*size bytes (no zero-fill first).
void extract_box_into(std::span<std::byte> out, std::span<const std::byte> src, dims3 dims, scalar_type type, const box3& box);
// Writes `part` (the voxels of `part_box`, x fastest) into `dst`, clipped to `region`
// (which must lie in both part_box and the volume).
void insert_box(std::span<std::byte> dst, dims3 dims, scalar_type type, std::span<const std::byte> part,
                const box3& part_box, const box3& region);

struct series;

// Writes `in` bricked for n nodes as directory `out`: one file per step plus the index. The store
// is written whole in a temporary directory beside `out` and then renamed into place (exchanged
// with an old store there), so a reader sees the old store or the new one, never a mix; on any
// failure `out` is as it was. `out` must be absent, empty, or a bricked store. Ranges resolved
// for `in` are written to the index. With a codec other than `uncompressed` each brick is
// encoded (check_codec_fits first), then decoded as a reader will decode it, and the index
// (version 2) records the codec, every brick's offset, length and checksum, and each step's
// input and decoded min/max; without, the store is version 1, as before codecs.
// `range_chosen`: `range` is the person's (--range), not the data's; a reader then keeps it as
// it is instead of widening it to the decoded values. Prints nothing; returns the layout.
bricked_layout convert_to_bricked(const series& in, const std::filesystem::path& out, int n,
                                  value_range range, const brick_codec& codec = uncompressed{}, bool range_chosen = false);

// Brick `brick` of step `step` of the bricked store `in`, from `stored` (the bytes
// layout.where(step, brick) names, as read), into `out` (its box's voxels): decoded after its
// checksum is checked, or copied for an uncompressed store. Any thread; reads only `in`.
// Throws tvvr::error "FILE: brick B: PROBLEM" (a corrupt or cut brick) naming the step file.
void decode_stored_brick(const series& in, int step, int brick, std::span<const std::byte> stored, std::span<std::byte> out);

// Opens the bricked store whose index is `index` (DIR/bricked.json); open_series calls it for
// a directory that holds an index. Steps' data are the step files, offset 0, whole length.
series open_bricked_store(const std::filesystem::path& index);

}  // namespace tvvr
