// A time series of volumes on disk: discovery (directory, glob, list), natural order, the
// per-step read descriptors, decoding of read bytes, and the min/max of voxels (the run's value
// range is pipeline/range.hpp's).
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include "common/value_range.hpp"
#include "volume/box.hpp"
#include "volume/bricked.hpp"
#include "volume/nrrd.hpp"
#include "volume/raw.hpp"
#include "volume/scalar.hpp"

namespace tvvr {

// What is needed to read one step: the bytes [offset, offset + length) of `data`.
struct step_file {
    std::filesystem::path source;   // the file that is the step (.nrrd, .nhdr, .raw, bricked step file)
    std::filesystem::path data;     // the file holding its bytes (same as source unless detached)
    std::uint64_t offset = 0;       // first byte to read
    std::uint64_t length = 0;       // bytes to read (the compressed length for gzip)
    encoding enc = encoding::raw;
    bool big_endian = false;
    std::uint64_t skip_decoded = 0; // gzip: decompressed bytes to drop before the voxels (byte skip, time index)
    std::optional<value_range> header_range;  // min/max of this step's header
    std::optional<double> time;     // physical time, when the format says it

    // What the decoded bytes hold before they are voxels: `components` interleaved values of
    // `stored` per voxel; the series keeps `component` (or the magnitude, component < 0).
    scalar_type stored = scalar_type::u8;
    int components = 1;
    int component = 0;
    bool vtk_base64 = false;        // vtk_blocks: the block is base64 text
    bool vtk_zlib = false;          // vtk_blocks: vtkZLibDataCompressor blocks
    int vtk_header_bytes = 4;       // vtk_blocks: UInt32 (4) or UInt64 (8) header integers
    std::string variable;           // hdf5, netcdf: the dataset or variable to read
    std::int64_t time_index = -1;   // hdf5, netcdf: index along the time dimension; -1 for 3-D
};

struct series {
    std::vector<step_file> steps;   // natural order of the step file names
    dims3 dims;
    scalar_type type = scalar_type::u8;
    std::array<double, 3> spacing{1.0, 1.0, 1.0};  // of the first step
    std::optional<value_range> header_range;       // union of the headers' min/max, when every step has them
    std::optional<bricked_layout> bricked;         // set for a bricked store (tvvr convert)
    std::array<double, 3> origin{0.0, 0.0, 0.0};   // of the first step
    std::string format;        // "NRRD", "VTK XML ImageData", "NetCDF", ... (tvvr info)
    std::string variable;      // the array, variable or dataset read; empty where a file has one
    std::string time_units;    // of the steps' times, when the format says (NetCDF CF units)

    // The physical time of step `step`, when the files say it.
    std::optional<double> time_of(int step) const { return steps.at(static_cast<std::size_t>(step)).time; }

    int size() const { return static_cast<int>(steps.size()); }
    std::uint64_t voxel_bytes() const { return static_cast<std::uint64_t>(dims.count()) * scalar_size(type); }
};

// Finds the steps of INPUT: each string is a directory (its .nrrd, .nhdr and .raw files, or a
// bricked store), a glob pattern, or a file. Steps sort in natural order (step_2 before
// step_10). A data file that a .nhdr of the inputs names is that header's step, not a step of
// its own. All steps must agree in sizes and type; the first that does not is named.
// Throws tvvr::error for an empty input, an unreadable or malformed file, a file shorter than
// its header says, or a mismatch.
series open_series(const std::vector<std::string>& inputs, const raw_options& raw = {});

// Turns the bytes of step `step` as read from disk ([offset, offset+length) of its data file)
// into native-endian voxels, x fastest: gunzips and byte-swaps as the header says. For a
// bricked store it assembles the whole volume from the bricks. Takes ownership of `file_bytes`
// and returns it (reused) when no conversion changes its size.
std::vector<std::byte> decode_step(const series& s, int step, std::vector<std::byte> file_bytes);

// Reads and decodes one step with ordinary blocking reads (tools and tests; not the pipeline).
std::vector<std::byte> read_step(const series& s, int step);

// The smallest and largest finite value of native voxels.
value_range scan_range(std::span<const std::byte> voxels, scalar_type type);


// "a2" < "a10": digit runs compare as numbers, the rest byte by byte.
bool natural_less(std::string_view a, std::string_view b);

}  // namespace tvvr
