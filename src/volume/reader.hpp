// What every format reader gives open_series: the steps one file holds, as read descriptors
// plus what they say about the volume. One reader per format, one file each, and one table
// (format_table) from file names to readers.
#pragma once

#include <array>
#include <filesystem>
#include <functional>
#include <optional>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "volume/raw.hpp"
#include "volume/series.hpp"

namespace tvvr {

// One step as a reader describes it, before open_series checks that the steps agree.
struct described {
    step_file file;
    dims3 dims;
    scalar_type type = scalar_type::u8;  // of the voxels after decoding (the component chosen)
    std::array<double, 3> spacing{1.0, 1.0, 1.0};
    std::array<double, 3> origin{0.0, 0.0, 0.0};
    std::string format;      // "NRRD", "VTK XML ImageData", ...
    std::string variable;    // what --var chose (or the default), empty where a file holds one
    std::string time_units;
    std::string units;       // of the values, when the file says (CF "units")
};

// --var as written: NAME, NAME:N (component N, from 0) or NAME:magnitude.
struct variable_spec {
    std::string name;           // empty: the format's default
    std::optional<int> component;
    bool magnitude = false;
};
variable_spec parse_variable(const std::string& text);

// Sets f.stored/components/component and d.type for an array of `components` values of
// `stored` per voxel, as `spec` asks; throws tvvr::error naming `where` when the spec does not
// fit (a component out of range; a multi-component array without a choice).
void choose_component(described& d, scalar_type stored, int components, const variable_spec& spec,
                      const std::string& where);

// The readers. Each throws tvvr::error naming the file and the problem.
std::vector<described> describe_nrrd(const std::filesystem::path& path, const raw_options& opt);   // nrrd.cpp
described describe_raw(const std::filesystem::path& path, const raw_options& opt);                // raw.cpp
described describe_vti(const std::filesystem::path& path, const raw_options& opt);                // vti.cpp
// .pvd and .vti.series: the steps of the collection in the order of their times.
std::vector<described> describe_collection(const std::filesystem::path& path, const raw_options& opt);
std::vector<described> describe_legacy_vtk(const std::filesystem::path& path, const raw_options& opt);
std::vector<described> describe_bov(const std::filesystem::path& path, const raw_options& opt);
std::vector<described> describe_netcdf(const std::filesystem::path& path, const raw_options& opt);
std::vector<described> describe_hdf5(const std::filesystem::path& path, const raw_options& opt);

// One row of the format table: the file names a format is found by, and its reader.
struct format_reader {
    std::string_view format;                     // the format's family, as messages name it
    std::span<const std::string_view> suffixes;  // ".nrrd", ".nhdr"; ".series" ends "x.vti.series"
    std::vector<described> (*describe)(const std::filesystem::path& path, const raw_options& opt);
    bool collection = false;  // lists other files as its steps (in time order): the only input
    bool data_only = false;   // may be the data file that another input's header names (.raw)
};

// Every format tvvr reads, in the order open_series lists them in messages.
std::span<const format_reader> format_table();

// The row whose suffix ends `path`'s file name, or nullptr (not a volume file).
const format_reader* reader_for(const std::filesystem::path& path);

// Every suffix of the table, ", "-separated (the last after `last_separator`), for messages.
std::string format_suffixes(std::string_view last_separator = ", ");

// Helpers the readers share.
// Sets d.file.cf from a variable's CF attributes, as `attribute(name, n)` gives them (n numbers,
// or nothing), and d.type to float (double for double data) when they mask or pack the values.
// A scale_factor or add_offset that is not finite, or a scale of 0, is refused naming `where`.
void apply_cf_attributes(described& d, const std::function<std::optional<std::vector<double>>(const char*, std::size_t)>& attribute,
                         const std::string& where);
// Throws for --var on a format that holds one unnamed volume (`what`: "a NRRD file", ...):
// it was ignored without a word.
void refuse_variable(const std::filesystem::path& path, const std::string& what, const raw_options& opt);
// A range attribute's two values (CF actual_range, valid_range) as a range when both are finite
// and lo <= hi; nothing otherwise (the values are then scanned).
std::optional<value_range> ordered_range(const std::optional<std::vector<double>>& lo_hi);
std::uint64_t file_size_of(const std::filesystem::path& p);
std::string dims_text(dims3 d);
// Throws unless [offset, offset + length) lies inside `data` (`who` describes the claim).
void require_bytes(const std::filesystem::path& data, std::uint64_t offset, std::uint64_t length,
                   const std::string& who);

}  // namespace tvvr
