// Header-less raw volumes: the Open SciVis name convention and explicit options, plus the
// small parsers the command line shares (dims "XxYxZ", type names, "lo,hi" ranges).
#pragma once

#include <array>
#include <optional>
#include <string>
#include <string_view>

#include "common/value_range.hpp"
#include "volume/box.hpp"
#include "volume/scalar.hpp"

namespace tvvr {

// What the command line says about raw files (and the range of any series).
struct raw_options {
    std::optional<dims3> dims;          // --dims XxYxZ, overrides the file name
    std::optional<scalar_type> type;    // --type, overrides the file name
    bool big_endian = false;            // --big-endian
    std::optional<value_range> range;   // --range lo,hi
    std::string variable;               // --var NAME, NAME:N or NAME:magnitude (VTK, NetCDF, HDF5, BOV)
    bool time_axis = false;             // --time-axis: a 4-D NRRD's last axis is time without `kinds`
    std::optional<std::array<double, 3>> spacing;  // --spacing X,Y,Z: every step's, instead of the files'
    std::optional<std::array<double, 3>> origin;   // --origin X,Y,Z: every step's, instead of the files'
    bool skip_unreadable = false;       // --on-error skip: a file that cannot be opened is left out, named
    bool first_of_several = false;      // tvvr info: with several variables that fit and no --var, the first (not an error)
};

// dims and type read from a name like "skull_256x256x256_uint8.raw" (Open SciVis datasets).
struct raw_name {
    dims3 dims;
    scalar_type type;
};
std::optional<raw_name> parse_raw_name(std::string_view filename);
// Why a name that follows the convention's shape (NAME_AxBxC_TYPE.raw) gives no sizes and type:
// "the sizes 99999x99999x99999 in the name overflow ..." or "the type 'complex' in the name is
// unknown ..."; empty when the name parses or does not try the convention at all.
std::string raw_name_problem(std::string_view filename);

// "128" (a cube) or "256x128x64"; throws tvvr::error naming `what` when malformed.
dims3 parse_dims(std::string_view s, const std::string& what);
// "u8", "uint8", "f32", "float", "float32", "int16", ...; nothing when unknown.
std::optional<scalar_type> parse_scalar_type(std::string_view s);
// "lo,hi" with lo < hi; throws tvvr::error naming `what` when malformed.
value_range parse_range(std::string_view s, const std::string& what);

}  // namespace tvvr
