// Colour maps read as ParaView applies them (built-in presets and JSON files), and the table.
#include "render/transfer_function.hpp"

#include <algorithm>
#include <cassert>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <sstream>
#include <string_view>

#include <nlohmann/json.hpp>

#include "common/error.hpp"
#include "common/stream_text.hpp"
#include "common/parse_json.hpp"
#include "common/read_file.hpp"

namespace tvvr::render {

// src/render/presets/*.json, embedded by the build (presets/embed.py).
extern const std::string_view builtin_preset_files[];
extern const int builtin_preset_files_count;

namespace {

// The built-in maps, tvvr's first: parsed once, read only afterwards.
const std::vector<nlohmann::json>& builtin_maps() {
    static const std::vector<nlohmann::json> maps = [] {
        std::vector<nlohmann::json> v;
        for (int i = 0; i < builtin_preset_files_count; ++i)
            for (auto& m : nlohmann::json::parse(builtin_preset_files[i])) v.push_back(std::move(m));
        return v;
    }();
    return maps;
}

// ParaView 5.10 renamed the matplotlib maps; both names find them.
std::string canonical_preset(const std::string& name) {
    if (name == "Viridis" || name == "Inferno" || name == "Plasma") return name + " (matplotlib)";
    return name;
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

std::string number_text(double v) {
    char b[32];
    std::snprintf(b, sizeof b, "%g", v);
    return b;
}

std::string list_names(const std::vector<std::string>& names) {
    std::string s;
    for (std::size_t i = 0; i < names.size() && i < 12; ++i) s += (i ? ", " : "") + ("\"" + names[i] + "\"");
    if (names.size() > 12) s += ", ... (" + std::to_string(names.size()) + " in all)";
    return s;
}

// The one colour map of `doc` that the request names.
const nlohmann::json& pick_map(const nlohmann::json& doc, const std::string& want, const std::string& where) {
    if (!doc.is_array()) {
        if (!want.empty() && !(doc.contains("Name") && doc["Name"] == want))
            throw error(where + ": holds no colour map named \"" + want + "\"");
        return doc;
    }
    if (doc.empty()) throw error(where + ": an empty list, expected a ParaView colour map object");
    std::vector<std::string> names;
    for (const auto& m : doc)
        if (m.is_object() && m.contains("Name") && m["Name"].is_string()) names.push_back(m["Name"].get<std::string>());
    if (want.empty()) {
        if (doc.size() == 1) return doc.front();
        throw error(where + ": holds " + std::to_string(doc.size()) + " colour maps; pick one with --tf-name (" +
                    list_names(names) + ")");
    }
    for (const auto& m : doc)
        if (m.is_object() && m.contains("Name") && m["Name"] == want) return m;
    throw error(where + ": holds no colour map named \"" + want + "\" (it has " + list_names(names) + ")");
}

transfer_function from_json(const nlohmann::json& doc, const std::string& where, const tf_request& req, value_range range) {
    if (!doc.is_object()) throw error(where + ": not a ParaView colour map object");
    if (!doc.contains("RGBPoints")) {
        if (doc.contains("IndexedColors"))
            throw error(where + ": an indexed (categorical) colour map; tvvr needs one with \"RGBPoints\"");
        throw error(where + ": not a ParaView colour map: no \"RGBPoints\"");
    }
    const double span = range.hi - range.lo;
    if (!(span > 0)) throw error(where + ": the value range is empty, cannot place the colour map");
    if (req.scale == value_scale::log && !(range.lo > 0))
        throw error("--scale log: the value range " + number_text(range.lo) + " .. " + number_text(range.hi) +
                    " is not positive, and log10 needs values above 0; give --range LO,HI with 0 < LO < HI (voxels "
                    "<= 0 are then masked, drawn as NaN)");
    // Colours and opacities outside [0, 1] would make table entries that are not premultiplied
    // colours (rgb > alpha) or not colours at all; ParaView's own maps stay inside.
    auto unit = [&](double v, const char* key, const char* what) {
        if (!(v >= 0.0 && v <= 1.0))
            throw error(where + ": \"" + key + "\": " + what + " " + std::to_string(v) + " is outside [0, 1]");
        return v;
    };

    transfer_function tf;
    tf.name = doc.contains("Name") && doc["Name"].is_string() ? doc["Name"].get<std::string>() : where;
    if (doc.contains("ColorSpace")) {
        if (!doc["ColorSpace"].is_string()) throw error(where + ": \"ColorSpace\" is not a name");
        tf.space = parse_colour_space(doc["ColorSpace"].get<std::string>(), where);
    }
    const auto rgb = numbers(doc, "RGBPoints", 4, where);

    // The map from file x to normalized [0, 1]: ParaView's rescale takes the colour points' span
    // onto the data range, i.e. onto [0, 1] here; otherwise x is a data value.
    double x0 = range.lo, xspan = span;
    if (req.placement == tf_placement::data_range) {
        x0 = rgb.front();
        xspan = rgb[rgb.size() - 4] - rgb.front();
        if (!(xspan > 0)) xspan = 1;  // one colour point (or all at one x): a constant map
    }
    auto norm = [&](double x) {
        // A data value (preset_range) is placed on the run's scale; the file's own span maps
        // linearly onto the normalized range, which is log10 of the values on the log scale
        // (ParaView rescales a map in log space when UseLogScale is on).
        if (req.placement == tf_placement::preset_range && req.scale == value_scale::log && !(x > 0))
            throw error(where + ": x value " + number_text(x) + " is not above 0, so it has no place on the log scale");
        const double n = req.placement == tf_placement::preset_range ? normalized(x, range, req.scale) : (x - x0) / xspan;
        if (!std::isfinite(n))
            throw error(where + ": x value " + std::to_string(x) + " is too far outside the value range [" +
                        std::to_string(range.lo) + ", " + std::to_string(range.hi) + "] to place");
        return n;
    };
    for (std::size_t i = 0; i < rgb.size(); i += 4)
        tf.colors.push_back({norm(rgb[i]), unit(rgb[i + 1], "RGBPoints", "colour component"),
                             unit(rgb[i + 2], "RGBPoints", "colour component"), unit(rgb[i + 3], "RGBPoints", "colour component")});
    if (doc.contains("Points")) {
        const auto pts = numbers(doc, "Points", 4, where);
        for (std::size_t i = 0; i < pts.size(); i += 4)
            tf.opacities.push_back({norm(pts[i]), unit(pts[i + 1], "Points", "opacity"), unit(pts[i + 2], "Points", "midpoint"),
                                    unit(pts[i + 3], "Points", "sharpness")});
    } else {
        tf.opacities = {{tf.colors.front().x, 0.0}, {tf.colors.back().x, 0.2}};
    }
    if (doc.contains("NanColor")) {
        const auto& n = doc["NanColor"];
        if (!n.is_array() || n.size() != 3 || !n[0].is_number() || !n[1].is_number() || !n[2].is_number())
            throw error(where + ": \"NanColor\" is not [r, g, b]");
        double opacity = 1.0;
        if (doc.contains("NanOpacity")) {
            if (!doc["NanOpacity"].is_number()) throw error(where + ": \"NanOpacity\" is not a number");
            opacity = unit(doc["NanOpacity"].get<double>(), "NanOpacity", "opacity");
        }
        tf.nan_color = std::array<double, 4>{unit(n[0].get<double>(), "NanColor", "colour component"),
                                             unit(n[1].get<double>(), "NanColor", "colour component"),
                                             unit(n[2].get<double>(), "NanColor", "colour component"), opacity};
    }
    if (!(req.opacity_scale >= 0 && std::isfinite(req.opacity_scale)))
        throw error("--opacity-scale " + std::to_string(req.opacity_scale) + ": must be 0 or more");
    tf.opacity_scale = req.opacity_scale;
    tf.scale = req.scale;
    // --nan-color and --nan-opacity over the map's own: each replaces only its part, as setting
    // ParaView's NanColor leaves NanOpacity.
    if (req.nan_opacity && !(*req.nan_opacity >= 0.0 && *req.nan_opacity <= 1.0))
        throw error("--nan-opacity " + number_text(*req.nan_opacity) + ": must be in [0, 1]");
    if (req.nan_color) {
        const auto& c = *req.nan_color;
        assert(c[0] >= 0 && c[0] <= 1 && c[1] >= 0 && c[1] <= 1 && c[2] >= 0 && c[2] <= 1);  // parsed so at the edge
        tf.nan_color = std::array<double, 4>{c[0], c[1], c[2], req.nan_opacity.value_or(tf.nan_color ? (*tf.nan_color)[3] : 1.0)};
    } else if (req.nan_opacity) {
        if (tf.nan_color) (*tf.nan_color)[3] = *req.nan_opacity;
        else if (*req.nan_opacity > 0)  // 0 asks for what the map does already
            throw error("--nan-opacity " + number_text(*req.nan_opacity) + ": " + where +
                        " has no NanColor (its NaN samples are transparent); give --nan-color R,G,B too");
    }
    return tf;
}

nlohmann::json read_json_file(const std::string& path) {
    std::error_code ec;
    if (!std::filesystem::exists(path, ec))
        throw error(path + ": no such preset (" + list_names(preset_names()) + ") and cannot open it as a file");
    // Bounded, and a FIFO or a device refused at once (common/read_file.hpp). Depth-limited:
    // 100 000 nested arrays overflowed the stack when the document was copied.
    return parse_json(read_control_file(path, json_limit_bytes, "a preset name or a ParaView colour-map JSON file"), path);
}

}  // namespace

double piecewise_opacity(const opacity_point& a, const opacity_point& b, double x) {
    if (!(b.x > a.x)) return b.alpha;
    double s = (x - a.x) / (b.x - a.x);
    // The midpoint moves where the segment reaches the mean of its ends; kept off the ends.
    const double mid = std::clamp(a.midpoint, 0.00001, 0.99999);
    s = s < mid ? 0.5 * s / mid : 0.5 + 0.5 * (s - mid) / (1.0 - mid);
    if (a.sharpness > 0.99) return s < 0.5 ? a.alpha : b.alpha;  // a step at the midpoint
    if (a.sharpness < 0.01) return (1 - s) * a.alpha + s * b.alpha;
    // Sharper: compress s towards the ends, then a cubic Hermite curve whose end tangents shrink
    // with the sharpness; the result stays between the two opacities.
    const double p = 1.0 + 10.0 * a.sharpness;
    if (s < 0.5) s = 0.5 * std::pow(2 * s, p);
    else if (s > 0.5) s = 1.0 - 0.5 * std::pow(2 * (1 - s), p);
    const double s2 = s * s, s3 = s2 * s;
    const double tangent = (1.0 - a.sharpness) * (b.alpha - a.alpha);
    const double v = (2 * s3 - 3 * s2 + 1) * a.alpha + (-2 * s3 + 3 * s2) * b.alpha + (s3 - 2 * s2 + s) * tangent + (s3 - s2) * tangent;
    return std::clamp(v, std::min(a.alpha, b.alpha), std::max(a.alpha, b.alpha));
}

std::array<double, 4> transfer_function::evaluate(double s) const {
    std::array<double, 4> out{0, 0, 0, 0};
    if (!colors.empty()) {
        rgb c;
        if (s <= colors.front().x) {
            c = {colors.front().r, colors.front().g, colors.front().b};
        } else if (s >= colors.back().x) {
            c = {colors.back().r, colors.back().g, colors.back().b};
        } else {
            auto it = std::upper_bound(colors.begin(), colors.end(), s, [](double v, const color_point& p) { return v < p.x; });
            const color_point& b = *it;
            const color_point& a = *(it - 1);
            const double w = b.x > a.x ? (s - a.x) / (b.x - a.x) : 1.0;
            c = interpolate(space, {a.r, a.g, a.b}, {b.r, b.g, b.b}, w);
        }
        out = {c[0], c[1], c[2], 0};
    }
    double alpha = 0;
    if (!opacities.empty()) {
        if (s <= opacities.front().x) {
            alpha = opacities.front().alpha;
        } else if (s >= opacities.back().x) {
            alpha = opacities.back().alpha;
        } else {
            auto it = std::upper_bound(opacities.begin(), opacities.end(), s, [](double v, const opacity_point& p) { return v < p.x; });
            alpha = piecewise_opacity(*(it - 1), *it, s);
        }
    }
    out[3] = std::clamp(alpha * opacity_scale, 0.0, 1.0);
    return out;
}

std::vector<std::string> preset_names() {
    std::vector<std::string> names;
    for (const auto& m : builtin_maps()) names.push_back(m["Name"].get<std::string>());
    return names;
}

transfer_function load_transfer_function(const tf_request& req, value_range range) {
    const std::string want = req.preset_or_path.empty() ? preset_names().front() : canonical_preset(req.preset_or_path);
    for (const auto& m : builtin_maps())
        if (m["Name"] == want) {
            if (!req.name.empty()) throw error("--tf-name " + req.name + ": only for a file that holds several colour maps, not the preset \"" + want + "\"");
            return from_json(m, "preset \"" + want + "\"", req, range);
        }
    const nlohmann::json doc = read_json_file(req.preset_or_path);
    return from_json(pick_map(doc, req.name, req.preset_or_path), req.preset_or_path, req, range);
}

transfer_function load_transfer_function(const std::string& preset_or_path, value_range range) {
    tf_request req;
    req.preset_or_path = preset_or_path;
    return load_transfer_function(req, range);
}

bool tf_table::any_visible(float lo, float hi) const {
    // Sample values in [lo, hi] interpolate between entries floor(lo*(n-1)) and floor(hi*(n-1))+1.
    const int n = static_cast<int>(entries.size());
    // One entry of margin below: an interpolated value may round an ulp outside [lo, hi].
    const int a = std::clamp(static_cast<int>(std::floor(lo * static_cast<float>(n - 1))) - 1, 0, n - 1);
    const int b = std::clamp(static_cast<int>(std::floor(hi * static_cast<float>(n - 1))) + 2, 0, n);
    return nonzero_prefix[static_cast<std::size_t>(b)] - nonzero_prefix[static_cast<std::size_t>(a)] > 0;
}

namespace {
std::array<float, 4> corrected(const std::array<double, 4>& c, double step_voxels) {
    const double a = c[3] >= 1.0 ? 1.0 : 1.0 - std::pow(1.0 - c[3], step_voxels);
    return {static_cast<float>(c[0] * a), static_cast<float>(c[1] * a), static_cast<float>(c[2] * a), static_cast<float>(a)};
}
}  // namespace

transfer_function blend(const transfer_function& a, const transfer_function& b, double w, double opacity_scale, int samples) {
    assert(samples >= 2);
    w = std::clamp(w, 0.0, 1.0);
    const colour_space space = a.space == b.space && (a.space == colour_space::rgb || a.space == colour_space::hsv ||
                                                      a.space == colour_space::lab)
                                   ? a.space
                                   : colour_space::lab;
    transfer_function ua = a, ub = b;  // opacities before the scale: the scale is interpolated apart
    ua.opacity_scale = ub.opacity_scale = 1.0;
    char weight[32];
    std::snprintf(weight, sizeof weight, "%.3f", w);
    transfer_function out;
    out.name = a.name + " -> " + b.name + " at " + weight;
    out.space = colour_space::rgb;  // samples this close are joined by straight lines
    out.opacity_scale = opacity_scale;
    out.scale = a.scale;
    for (int i = 0; i < samples; ++i) {
        const double x = static_cast<double>(i) / (samples - 1);
        const auto ca = ua.evaluate(x), cb = ub.evaluate(x);
        // At the ends the maps themselves, not a round trip through Lab.
        const rgb c = w == 0.0   ? rgb{ca[0], ca[1], ca[2]}
                      : w == 1.0 ? rgb{cb[0], cb[1], cb[2]}
                                 : interpolate(space, {ca[0], ca[1], ca[2]}, {cb[0], cb[1], cb[2]}, w);
        out.colors.push_back({x, c[0], c[1], c[2]});
        out.opacities.push_back({x, ca[3] + w * (cb[3] - ca[3]), 0.5, 0.0});
    }
    if (a.nan_color && b.nan_color) {
        std::array<double, 4> n;
        for (std::size_t k = 0; k < 4; ++k) n[k] = (*a.nan_color)[k] + w * ((*b.nan_color)[k] - (*a.nan_color)[k]);
        out.nan_color = n;
    } else {
        out.nan_color = w < 0.5 ? a.nan_color : b.nan_color;
    }
    return out;
}

tf_table make_table(const transfer_function& tf, double step_voxels, int size) {
    if (size < 2) throw error("transfer function table needs at least 2 entries");
    if (!(step_voxels > 0)) throw error("sample step must be positive");
    tf_table t;
    t.entries.resize(static_cast<std::size_t>(size));
    t.nonzero_prefix.assign(static_cast<std::size_t>(size) + 1, 0);
    for (int i = 0; i < size; ++i) {
        const auto e = corrected(tf.evaluate(static_cast<double>(i) / (size - 1)), step_voxels);
        t.entries[static_cast<std::size_t>(i)] = e;
        t.nonzero_prefix[static_cast<std::size_t>(i) + 1] = t.nonzero_prefix[static_cast<std::size_t>(i)] + (e[3] > 0 ? 1 : 0);
    }
    if (tf.nan_color) {
        auto c = *tf.nan_color;
        c[3] = std::clamp(c[3] * tf.opacity_scale, 0.0, 1.0);
        t.nan_entry = corrected(c, step_voxels);
    }
    return t;
}

}  // namespace tvvr::render
