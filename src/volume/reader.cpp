// What the readers share: file sizes and byte ranges, --var and the choice of a component.
#include "volume/reader.hpp"

#include <charconv>
#include <cmath>

#include "common/checked.hpp"
#include "common/error.hpp"
#include "common/regular_file.hpp"

namespace tvvr {

std::string dims_text(dims3 d) {
    return std::to_string(d.x) + "x" + std::to_string(d.y) + "x" + std::to_string(d.z);
}

std::uint64_t file_size_of(const std::filesystem::path& p) {
    require_regular_file(p, "a data file");
    std::error_code ec;
    const auto n = std::filesystem::file_size(p, ec);
    if (ec) throw error(p.string() + ": cannot open (" + ec.message() + ")");
    return n;
}

void require_bytes(const std::filesystem::path& data, std::uint64_t offset, std::uint64_t length, const std::string& who) {
    const std::uint64_t size = file_size_of(data);
    const auto end = checked_add(offset, length);
    if (!end || *end > size)
        throw error(data.string() + ": has " + std::to_string(size) + " bytes, but " + who + " needs " +
                    std::to_string(length) + " bytes from offset " + std::to_string(offset));
}

void apply_cf_attributes(described& d, const std::function<std::optional<std::vector<double>>(const char*, std::size_t)>& attribute,
                         const std::string& where) {
    cf_values& c = d.file.cf;
    auto one = [&](const char* name) -> std::optional<double> {
        if (auto v = attribute(name, 1)) return (*v)[0];
        return std::nullopt;
    };
    c.fill_value = one("_FillValue");
    c.missing_value = one("missing_value");
    if (auto r = attribute("valid_range", 2)) {
        c.valid_min = (*r)[0];
        c.valid_max = (*r)[1];
    } else {
        c.valid_min = one("valid_min");
        c.valid_max = one("valid_max");
    }
    // NaN bounds mask nothing (a comparison with NaN is false): left out, as if absent.
    for (auto* b : {&c.valid_min, &c.valid_max, &c.fill_value, &c.missing_value})
        if (*b && std::isnan(**b)) b->reset();
    if (auto s = one("scale_factor")) c.scale = *s;
    if (auto o = one("add_offset")) c.offset = *o;
    if (!std::isfinite(c.scale) || c.scale == 0 || !std::isfinite(c.offset))
        throw error(where + ": scale_factor " + std::to_string(c.scale) + " and add_offset " + std::to_string(c.offset) +
                    " do not unpack to values (finite, a scale other than 0)");
    if (c.active()) d.type = d.file.stored == scalar_type::f64 ? scalar_type::f64 : scalar_type::f32;
}

void refuse_variable(const std::filesystem::path& path, const std::string& what, const raw_options& opt) {
    if (opt.variable.empty()) return;
    throw error(path.string() + ": --var " + opt.variable + ": " + what +
                " holds one unnamed volume (--var chooses an array, variable or dataset of VTK, NetCDF, HDF5 and BOV files)");
}

std::optional<value_range> ordered_range(const std::optional<std::vector<double>>& v) {
    if (!v || v->size() != 2) return std::nullopt;
    const double lo = (*v)[0], hi = (*v)[1];
    if (!std::isfinite(lo) || !std::isfinite(hi) || !(lo <= hi)) return std::nullopt;
    return value_range{lo, hi};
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
