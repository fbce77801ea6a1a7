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
#include <string_view>
#include <variant>
#include <vector>

#include "common/value_range.hpp"
#include "volume/box.hpp"
#include "volume/bricked.hpp"
#include "volume/nrrd.hpp"
#include "volume/raw.hpp"
#include "volume/scalar.hpp"

namespace tvvr {

// How the bytes read for a step become its values: one alternative per encoding, each with the
// fields only it needs and its decoder, defined in the file of the format (or the shared
// encoding) that reads it. decode_step visits the alternative a step holds.
struct step_file;

// The values as stored, in the file's byte order (NRRD raw, raw files, BOV, legacy VTK BINARY,
// contiguous HDF5 datasets).
struct raw_bytes {
    static constexpr bool native_order = false;
    std::string name() const { return "raw"; }
    std::vector<std::byte> decode(std::vector<std::byte> in, const step_file& f, std::uint64_t bytes) const;  // decode.cpp
};

// A gzip or zlib stream (NRRD): inflated whole, `skip` decompressed bytes dropped before the
// values (the byte skip, and earlier time steps of a 4-D file).
struct gzip_stream {
    std::uint64_t skip = 0;
    static constexpr bool native_order = false;
    std::string name() const { return "gzip"; }
    std::vector<std::byte> decode(std::vector<std::byte> in, const step_file& f, std::uint64_t bytes) const;  // nrrd.cpp
};

// Whitespace-separated numbers (VTK XML `format="ascii"`, legacy VTK ASCII).
struct ascii_text {
    static constexpr bool native_order = true;
    std::string name() const { return "ASCII"; }
    std::vector<std::byte> decode(std::vector<std::byte> in, const step_file& f, std::uint64_t bytes) const;  // ascii.cpp
};

// One VTK XML data block (vtk_blocks.hpp): inline `binary` or appended, raw or base64 text,
// optionally in vtkZLibDataCompressor blocks, its header integers UInt32 (4) or UInt64 (8).
struct vtk_block {
    bool base64 = false;
    bool zlib = false;
    int header_bytes = 4;
    static constexpr bool native_order = false;
    std::string name() const;
    std::vector<std::byte> decode(std::vector<std::byte> in, const step_file& f, std::uint64_t bytes) const;  // vtk_blocks.cpp
};

// What a format's own library reads out of a whole file in memory: the dataset or variable,
// and the index along its time dimension (-1 for a 3-D one).
struct library_selection {
    std::string variable;
    std::int64_t time_index = -1;
};

// A chunked, filtered or virtual HDF5 dataset, decoded by libhdf5 from the file's bytes; a
// virtual one (its values in other datasets, named relative to its file) from the file by path.
struct hdf5_dataset : library_selection {
    bool virtual_sources = false;
    static constexpr bool native_order = true;
    std::string name() const { return "HDF5 (chunked or filtered: decoded by libhdf5)"; }
    std::vector<std::byte> decode(std::vector<std::byte> in, const step_file& f, std::uint64_t bytes) const;  // hdf5.cpp
};

// A NetCDF variable, decoded by libnetcdf from the file's bytes (it gives no offsets).
struct netcdf_variable : library_selection {
    static constexpr bool native_order = true;
    std::string name() const { return "NetCDF (decoded by libnetcdf)"; }
    std::vector<std::byte> decode(std::vector<std::byte> in, const step_file& f, std::uint64_t bytes) const;  // netcdf.cpp
};

using step_encoding = std::variant<raw_bytes, gzip_stream, ascii_text, vtk_block, hdf5_dataset, netcdf_variable>;

// CF conventions (NetCDF, and HDF5 datasets that carry the same attributes), applied after
// decoding: a value equal to `fill_value` or `missing_value`, or outside [valid_min, valid_max]
// (compared as stored), is masked: NaN, which the run counts and draws as NaN; the others become
// value * scale + offset, computed in double and kept as float (double for double data).
struct cf_values {
    std::optional<double> fill_value, missing_value, valid_min, valid_max;
    double scale = 1.0, offset = 0.0;
    bool active() const { return fill_value || missing_value || valid_min || valid_max || scale != 1.0 || offset != 0.0; }
};

// What is needed to read one step: the bytes [offset, offset + length) of `data`, and how they
// decode. Each decoder gets exactly those bytes and returns `components` interleaved values of
// `stored` per voxel, which decode_step turns into native voxels of the series' type.
struct step_file {
    std::filesystem::path source;   // the file that is the step (.nrrd, .nhdr, .raw, bricked step file)
    std::filesystem::path data;     // the file holding its bytes (same as source unless detached)
    std::uint64_t offset = 0;       // first byte to read
    std::uint64_t length = 0;       // bytes to read (the compressed length for gzip)
    step_encoding enc;
    bool big_endian = false;        // of the stored values, for the encodings not in native order
    std::optional<value_range> header_range;  // min/max of this step's header
    std::optional<double> time;     // physical time, when the format says it

    // What the decoded bytes hold before they are voxels: `components` interleaved values of
    // `stored` per voxel; the series keeps `component` (or the magnitude, component < 0).
    scalar_type stored = scalar_type::u8;
    int components = 1;
    int component = 0;
    cf_values cf;  // masks and packing of the values (NetCDF, HDF5); inactive for the other formats
};

// The dataset or variable a format's library reads for the step (empty for the other
// encodings), and its time index (-1 for a 3-D one or another encoding): with the byte range,
// what picks the step's values out of its file.
std::string_view step_variable(const step_file& f);
std::int64_t step_time_index(const step_file& f);

// How the step's bytes are encoded, for tvvr info ("raw", "gzip", "VTK zlib blocks, base64", ...).
std::string encoding_name(const step_file& f);

// Where a step's voxels sit in world space: voxel (i, j, k) at origin + (i, j, k) * spacing
// (ParaView's Origin and Spacing of an image, VisIt's).
struct grid_geometry {
    std::array<double, 3> spacing{1.0, 1.0, 1.0};
    std::array<double, 3> origin{0.0, 0.0, 0.0};
    friend bool operator==(const grid_geometry&, const grid_geometry&) = default;
};

// The largest magnitude a spacing, an origin or a world box's corner may have, and the smallest a
// spacing may have: the ray caster holds positions, spacings and their inverses as floats
// (FLT_MAX is 3.4e38, the smallest normal float 1.2e-38); 1e30 and 1e-30 keep eight orders of
// magnitude of headroom for the camera's distances and the gradients' scale.
inline constexpr double max_world_coordinate = 1e30;
inline constexpr double min_spacing = 1e-30;

// Throws tvvr::error naming `where` unless every spacing lies in [min_spacing,
// max_world_coordinate], every origin and every corner of the world box of `dims` within
// +-max_world_coordinate, and the origin no further than 1e12 voxels from 0 (beyond, a double
// world coordinate no longer holds a thousandth of a voxel).
void check_geometry(const grid_geometry& g, dims3 dims, const std::string& where);

// One array or variable a file holds that a volume can be made of (tvvr info lists them).
struct array_entry {
    std::string name;
    std::string type;      // as the file names it ("Float32", "float", "int16", "FLOAT")
    int components = 1;
    std::string units;     // the file's `units` attribute (NetCDF, HDF5); empty where it says none
    std::string shape;     // as the file's dimensions say, where they say more than the sizes ("time=3,z=8,y=10,x=12")
    bool readable = true;  // of a type tvvr reads (64-bit integers are not)
};

struct series {
    std::vector<step_file> steps;   // natural order of the step file names
    dims3 dims;
    scalar_type type = scalar_type::u8;
    std::array<double, 3> spacing{1.0, 1.0, 1.0};  // of the first step
    std::optional<value_range> header_range;       // union of the headers' min/max, when every step has them
    std::optional<bricked_layout> bricked;         // set for a bricked store (tvvr convert)
    std::array<double, 3> origin{0.0, 0.0, 0.0};   // of the first step
    // Each step's spacing and origin where some step's differ from the first step's (one per
    // step, [0] the first's); empty where every step has the first's.
    std::vector<grid_geometry> step_geometry;
    // What --spacing and --origin replaced in every step ("spacing 1 1 2"), for the run's summary;
    // empty without them.
    std::string geometry_override;
    // The files left out when they were opened, one line each naming the file and why
    // (--on-error skip: a file still being written, cut short); the steps are the others.
    std::vector<std::string> skipped_at_open;
    // Every array or variable of the first step's file a volume can be made of; empty where the
    // format holds one unnamed volume (NRRD, raw, a bricked store).
    std::vector<array_entry> arrays;
    std::string format;        // "NRRD", "VTK XML ImageData", "NetCDF", ... (tvvr info)
    std::string variable;      // the array, variable or dataset read; empty where a file has one
    std::string time_units;    // of the steps' times, when the format says (NetCDF CF units)
    std::string units;         // of the values, when the format says (CF "units" of NetCDF and HDF5)

    // The physical time of step `step`, when the files say it.
    std::optional<double> time_of(int step) const { return steps.at(static_cast<std::size_t>(step)).time; }

    // Step `step`'s spacing and origin.
    grid_geometry geometry_of(int step) const {
        return step_geometry.empty() ? grid_geometry{spacing, origin} : step_geometry.at(static_cast<std::size_t>(step));
    }

    int size() const { return static_cast<int>(steps.size()); }
    std::uint64_t voxel_bytes() const { return static_cast<std::uint64_t>(dims.count()) * scalar_size(type); }
};

// Finds the steps of INPUT: each string is a directory (its files of every format in the format
// table, reader.hpp, or a bricked store), a glob pattern, or a file. Steps sort in natural order
// (step_2 before step_10). A .raw that a header of the inputs names as its data file (.nhdr,
// .bov) is that header's step, not a step of its own. All steps must agree in sizes and type; the
// first that does not is named. Spacing and origin may differ from step to step (each step is
// drawn where its world box is); raw.spacing and raw.origin replace them in every step. A
// directory holds files of one format: two are refused by name (a glob chooses), except that a
// directory holding one collection (.pvd, .vti.series) opens that collection.
// Throws tvvr::error for an empty input, an unreadable or malformed file, a file shorter than
// its header says, a geometry the renderer cannot hold (check_geometry), or a mismatch. With
// raw.skip_unreadable a file that cannot be opened (cut short, malformed) is left out and named
// in skipped_at_open instead, unless no step is left.
series open_series(const std::vector<std::string>& inputs, const raw_options& raw = {});

// Turns the bytes of step `step` as read from disk ([offset, offset+length) of its data file)
// into native-endian voxels, x fastest: gunzips and byte-swaps as the header says. For a
// bricked store it assembles the whole volume from the bricks. Takes ownership of `file_bytes`
// and returns it (reused) when no conversion changes its size.
std::vector<std::byte> decode_step(const series& s, int step, std::vector<std::byte> file_bytes);

// Whether the bytes read for `step` are already its native voxels, which decode_step would
// return unchanged (raw, in native byte order, one component, not a bricked store).
bool read_as_voxels(const series& s, int step);

// Reads and decodes one step with ordinary blocking reads (tools and tests; not the pipeline).
std::vector<std::byte> read_step(const series& s, int step);

// The smallest and largest finite value of native voxels; none when no voxel is finite.
std::optional<value_range> finite_range(std::span<const std::byte> voxels, scalar_type type);
// The same, [0, 1] when no voxel is finite (the range scan's rule).
value_range scan_range(std::span<const std::byte> voxels, scalar_type type);


// "a2" < "a10": digit runs compare as numbers, the rest byte by byte.
bool natural_less(std::string_view a, std::string_view b);

}  // namespace tvvr
