// Presets, ParaView colour-map JSON, and the opacity-corrected lookup table.
#include "render/transfer_function.hpp"

#include <algorithm>
#include <cmath>
#include <fstream>
#include <sstream>

#include <nlohmann/json.hpp>

#include "common/error.hpp"
#include "common/parse_json.hpp"
#include "common/regular_file.hpp"

namespace tvvr::render {
namespace {

template <class P, class F>
double piecewise(const std::vector<P>& pts, double s, F value) {
    if (pts.empty()) return 0;
    if (s <= pts.front().x) return value(pts.front());
    if (s >= pts.back().x) return value(pts.back());
    auto it = std::upper_bound(pts.begin(), pts.end(), s, [](double v, const P& p) { return v < p.x; });
    const P& b = *it;
    const P& a = *(it - 1);
    const double w = b.x > a.x ? (s - a.x) / (b.x - a.x) : 1.0;
    return value(a) + w * (value(b) - value(a));
}

transfer_function preset(const std::string& name) {
    transfer_function tf;
    tf.name = name;
    if (name == "vorticity") {
        // Vorticity magnitude is mostly small: the bulk stays clear, the tubes and sheets show.
        tf.colors = {{0.0, 0.05, 0.05, 0.25}, {0.2, 0.10, 0.35, 0.75}, {0.4, 0.20, 0.75, 0.85},
                     {0.6, 0.95, 0.85, 0.30}, {0.8, 0.95, 0.40, 0.10}, {1.0, 1.00, 0.95, 0.90}};
        tf.opacities = {{0.0, 0.0}, {0.12, 0.0}, {0.3, 0.04}, {0.6, 0.25}, {1.0, 0.6}};
    } else if (name == "cool-warm") {
        tf.colors = {{0.0, 0.23, 0.30, 0.75}, {0.5, 0.87, 0.87, 0.87}, {1.0, 0.71, 0.02, 0.15}};
        tf.opacities = {{0.0, 0.0}, {0.1, 0.0}, {1.0, 0.5}};
    } else if (name == "grayscale") {
        tf.colors = {{0.0, 0.0, 0.0, 0.0}, {1.0, 1.0, 1.0, 1.0}};
        tf.opacities = {{0.0, 0.0}, {1.0, 0.3}};
    } else if (name == "hot") {
        tf.colors = {{0.0, 0.0, 0.0, 0.0}, {0.35, 0.9, 0.0, 0.0}, {0.7, 1.0, 0.9, 0.0}, {1.0, 1.0, 1.0, 1.0}};
        tf.opacities = {{0.0, 0.0}, {0.2, 0.0}, {1.0, 0.5}};
    }
    return tf;
}

std::vector<double> numbers(const nlohmann::json& j, const char* key, std::size_t group, const std::string& where) {
    const auto& a = j.at(key);
    if (!a.is_array()) throw error(where + ": \"" + key + "\" is not a list of numbers");
    if (a.size() % group != 0 || a.empty())
        throw error(where + ": \"" + key + "\" has " + std::to_string(a.size()) + " numbers, need a non-empty multiple of " +
                    std::to_string(group));
    std::vector<double> v;
    v.reserve(a.size());
    for (const auto& x : a) {
        if (!x.is_number()) throw error(where + ": \"" + key + "\" holds a value that is not a number");
        v.push_back(x.get<double>());
    }
    for (std::size_t i = group; i < v.size(); i += group)
        if (v[i] < v[i - group]) throw error(where + ": \"" + key + "\" x values are not in increasing order");
    return v;
}

transfer_function from_paraview(const std::string& path, value_range range) {
    require_regular_file(path, "a preset name or a ParaView colour-map JSON file");  // a FIFO would block
    std::ifstream in(path);
    if (!in) throw error(path + ": no such preset (" + [] {
        std::string s;
        for (const auto& n : preset_names()) s += (s.empty() ? "" : ", ") + n;
        return s;
    }() + ") and cannot open it as a file");
    std::stringstream text;
    text << in.rdbuf();
    nlohmann::json doc = parse_json(text.str(), path);
    if (doc.is_array()) {
        if (doc.empty()) throw error(path + ": an empty list, expected a ParaView colour map object");
        doc = doc.front();
    }
    if (!doc.is_object() || !doc.contains("RGBPoints"))
        throw error(path + ": not a ParaView colour map: no \"RGBPoints\"");
    const double span = range.hi - range.lo;
    if (!(span > 0)) throw error(path + ": the value range is empty, cannot place the colour map");
    auto norm = [&](double x) {
        const double n = (x - range.lo) / span;
        if (!std::isfinite(n))
            throw error(path + ": x value " + std::to_string(x) + " is too far outside the value range [" +
                        std::to_string(range.lo) + ", " + std::to_string(range.hi) + "] to place");
        return n;
    };
    // Colours and opacities outside [0, 1] would make table entries that are not premultiplied
    // colours (rgb > alpha) or not colours at all; ParaView's own maps stay inside.
    auto unit = [&](double v, const char* key, const char* what) {
        if (!(v >= 0.0 && v <= 1.0))
            throw error(path + ": \"" + key + "\": " + what + " " + std::to_string(v) + " is outside [0, 1]");
        return v;
    };

    transfer_function tf;
    tf.name = doc.contains("Name") && doc["Name"].is_string() ? doc["Name"].get<std::string>() : path;
    const auto rgb = numbers(doc, "RGBPoints", 4, path);
    for (std::size_t i = 0; i < rgb.size(); i += 4)
        tf.colors.push_back({norm(rgb[i]), unit(rgb[i + 1], "RGBPoints", "colour component"),
                             unit(rgb[i + 2], "RGBPoints", "colour component"), unit(rgb[i + 3], "RGBPoints", "colour component")});
    if (doc.contains("Points")) {
        const auto pts = numbers(doc, "Points", 4, path);
        for (std::size_t i = 0; i < pts.size(); i += 4) tf.opacities.push_back({norm(pts[i]), unit(pts[i + 1], "Points", "opacity")});
    } else {
        tf.opacities = {{tf.colors.front().x, 0.0}, {tf.colors.back().x, 0.2}};
    }
    return tf;
}

}  // namespace

std::array<double, 4> transfer_function::evaluate(double s) const {
    return {piecewise(colors, s, [](const color_point& p) { return p.r; }),
            piecewise(colors, s, [](const color_point& p) { return p.g; }),
            piecewise(colors, s, [](const color_point& p) { return p.b; }),
            std::clamp(piecewise(opacities, s, [](const opacity_point& p) { return p.alpha; }), 0.0, 1.0)};
}

std::vector<std::string> preset_names() { return {"vorticity", "cool-warm", "grayscale", "hot"}; }

transfer_function load_transfer_function(const std::string& preset_or_path, value_range range) {
    const auto names = preset_names();
    if (preset_or_path.empty()) return preset(names.front());
    if (std::find(names.begin(), names.end(), preset_or_path) != names.end()) return preset(preset_or_path);
    return from_paraview(preset_or_path, range);
}

bool tf_table::any_visible(float lo, float hi) const {
    // Sample values in [lo, hi] interpolate between entries floor(lo*(n-1)) and floor(hi*(n-1))+1.
    const int n = static_cast<int>(entries.size());
    // One entry of margin below: an interpolated value may round an ulp outside [lo, hi].
    const int a = std::clamp(static_cast<int>(std::floor(lo * static_cast<float>(n - 1))) - 1, 0, n - 1);
    const int b = std::clamp(static_cast<int>(std::floor(hi * static_cast<float>(n - 1))) + 2, 0, n);
    return nonzero_prefix[static_cast<std::size_t>(b)] - nonzero_prefix[static_cast<std::size_t>(a)] > 0;
}

tf_table make_table(const transfer_function& tf, double step_voxels, int size) {
    if (size < 2) throw error("transfer function table needs at least 2 entries");
    if (!(step_voxels > 0)) throw error("sample step must be positive");
    tf_table t;
    t.entries.resize(static_cast<std::size_t>(size));
    t.nonzero_prefix.assign(static_cast<std::size_t>(size) + 1, 0);
    for (int i = 0; i < size; ++i) {
        const auto c = tf.evaluate(static_cast<double>(i) / (size - 1));
        const double a = c[3] >= 1.0 ? 1.0 : 1.0 - std::pow(1.0 - c[3], step_voxels);
        t.entries[static_cast<std::size_t>(i)] = {static_cast<float>(c[0] * a), static_cast<float>(c[1] * a),
                                                  static_cast<float>(c[2] * a), static_cast<float>(a)};
        t.nonzero_prefix[static_cast<std::size_t>(i) + 1] = t.nonzero_prefix[static_cast<std::size_t>(i)] + (a > 0 ? 1 : 0);
    }
    return t;
}

}  // namespace tvvr::render
