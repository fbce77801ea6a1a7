// The format table: which reader a file name's suffix calls (reader.hpp). Kept apart from the
// readers' shared helpers (reader.cpp), so that a fuzz target can build one reader alone.
#include <array>
#include <filesystem>

#include "volume/reader.hpp"

namespace tvvr {
namespace {

template <std::size_t N>
using names = std::array<std::string_view, N>;
constexpr names<2> nrrd_suffixes{".nrrd", ".nhdr"};
constexpr names<1> raw_suffixes{".raw"};
constexpr names<1> vti_suffixes{".vti"};
constexpr names<2> collection_suffixes{".pvd", ".series"};
constexpr names<1> legacy_suffixes{".vtk"};
constexpr names<1> bov_suffixes{".bov"};
constexpr names<3> netcdf_suffixes{".nc", ".nc4", ".cdf"};
constexpr names<3> hdf5_suffixes{".h5", ".hdf5", ".he5"};

const std::array<format_reader, 8> table{{
    {"NRRD", nrrd_suffixes, describe_nrrd},
    {"raw", raw_suffixes, [](const std::filesystem::path& p, const raw_options& o) { return std::vector{describe_raw(p, o)}; },
     false, true},
    {"VTK XML ImageData", vti_suffixes,
     [](const std::filesystem::path& p, const raw_options& o) { return std::vector{describe_vti(p, o)}; }},
    {"ParaView collection", collection_suffixes, describe_collection, true},
    {"legacy VTK", legacy_suffixes, describe_legacy_vtk},
    {"VisIt BOV", bov_suffixes, describe_bov},
    {"NetCDF", netcdf_suffixes, describe_netcdf},
    {"HDF5", hdf5_suffixes, describe_hdf5},
}};

}  // namespace

std::span<const format_reader> format_table() { return table; }

const format_reader* reader_for(const std::filesystem::path& path) {
    const std::string name = path.filename().string();
    for (const auto& r : table)
        for (const auto x : r.suffixes)
            // ".series" names "x.vti.series", never a bare ".series"; the others are extensions.
            if (name.size() > x.size() && name.ends_with(x) &&
                (x == ".series" || path.extension() == x))
                return &r;
    return nullptr;
}

std::string format_suffixes(std::string_view last_separator) {
    std::vector<std::string_view> all;
    for (const auto& r : table) all.insert(all.end(), r.suffixes.begin(), r.suffixes.end());
    std::string s;
    for (std::size_t i = 0; i < all.size(); ++i)
        s += std::string(i == 0 ? "" : i + 1 == all.size() ? last_separator : ", ") + std::string(all[i]);
    return s;
}

}  // namespace tvvr
