// What every format reader gives open_series: the steps one file holds, as read descriptors
// plus what they say about the volume. One reader per format, one file each.
#pragma once

#include <array>
#include <filesystem>
#include <optional>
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
std::vector<described> describe_nrrd(const std::filesystem::path& path, const raw_options& opt);
described describe_raw(const std::filesystem::path& path, const raw_options& opt);
described describe_vti(const std::filesystem::path& path, const raw_options& opt);
// .pvd and .vti.series: the steps of the collection in the order of their times.
std::vector<described> describe_collection(const std::filesystem::path& path, const raw_options& opt);
std::vector<described> describe_legacy_vtk(const std::filesystem::path& path, const raw_options& opt);
std::vector<described> describe_bov(const std::filesystem::path& path, const raw_options& opt);
std::vector<described> describe_netcdf(const std::filesystem::path& path, const raw_options& opt);
std::vector<described> describe_hdf5(const std::filesystem::path& path, const raw_options& opt);

// Helpers the readers share.
std::uint64_t file_size_of(const std::filesystem::path& p);
std::string dims_text(dims3 d);
// Throws unless [offset, offset + length) lies inside `data` (`who` describes the claim).
void require_bytes(const std::filesystem::path& data, std::uint64_t offset, std::uint64_t length,
                   const std::string& who);

}  // namespace tvvr
