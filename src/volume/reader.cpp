// What the readers share: --var and the choice of a component.
#include "volume/reader.hpp"

#include <charconv>

#include "common/error.hpp"

namespace tvvr {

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
