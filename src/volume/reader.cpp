// What the readers share: the format table, --var and the choice of a component.
#include "volume/reader.hpp"

#include <array>
#include <charconv>

#include "common/error.hpp"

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

variable_spec parse_variable(const std::string& text) {
    variable_spec v;
    // HDF5 paths hold no ':'; a trailing ":N" or ":magnitude" is a component choice.
    const auto colon = text.rfind(':');
    if (colon == std::string::npos) {
        v.name = text;
        return v;
    }
    v.name = text.substr(0, colon);
    const std::string c = text.substr(colon + 1);
    if (c == "magnitude" || c == "mag") {
        v.magnitude = true;
    } else {
        int n = -1;
        auto [p, ec] = std::from_chars(c.data(), c.data() + c.size(), n);
        if (ec != std::errc{} || p != c.data() + c.size() || n < 0)
            throw error("--var " + text + ": expected NAME, NAME:N (a component, from 0) or NAME:magnitude");
        v.component = n;
    }
    if (v.name.empty()) throw error("--var " + text + ": no name before ':'");
    return v;
}

void choose_component(described& d, scalar_type stored, int components, const variable_spec& spec,
                      const std::string& where) {
    d.file.stored = stored;
    d.file.components = components;
    d.type = stored;
    d.file.component = 0;
    if (spec.magnitude) {
        d.file.component = -1;
        d.type = stored == scalar_type::f64 ? scalar_type::f64 : scalar_type::f32;
    } else if (spec.component) {
        if (*spec.component >= components)
            throw error(where + ": has " + std::to_string(components) + " component" + (components == 1 ? "" : "s") +
                        ", --var asks for component " + std::to_string(*spec.component));
        d.file.component = *spec.component;
    } else if (components != 1) {
        throw error(where + ": has " + std::to_string(components) + " components; choose one with --var " + spec.name +
                    ":N or --var " + spec.name + ":magnitude");
    }
}

}  // namespace tvvr
