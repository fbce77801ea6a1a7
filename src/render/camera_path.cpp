// Camera path JSON, the per-value Hermite spline, and the camera of one frame on a path.
#include "render/camera_path.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <sstream>

#include <nlohmann/json.hpp>

#include "common/error.hpp"
#include "common/stream_text.hpp"
#include "common/parse_json.hpp"
#include "common/read_file.hpp"

namespace tvvr::render {
namespace {

double number(const nlohmann::json& j, const char* key, const std::string& where) {
    if (!j.is_number()) throw error(where + ": \"" + key + "\" is not a number");
    const double v = j.get<double>();
    if (!std::isfinite(v)) throw error(where + ": \"" + key + "\" is not finite");
    return v;
}

}  // namespace

camera_path load_camera_path(const std::string& path) {
    // Bounded, and a FIFO or a device refused at once (common/read_file.hpp). With the nesting
    // limit: `doc = doc["keyframes"]` below copies recursively (100 000 nested lists under
    // "keyframes" died of SIGSEGV there).
    nlohmann::json doc = parse_json(read_control_file(path, json_limit_bytes, "a camera path (JSON)"), path);
    if (doc.is_object()) {
        if (!doc.contains("keyframes")) throw error(path + ": no \"keyframes\" list");
        doc = doc["keyframes"];
    }
    if (!doc.is_array() || doc.empty()) throw error(path + ": \"keyframes\" must be a non-empty list");
    camera_path p;
    for (std::size_t i = 0; i < doc.size(); ++i) {
        const auto& k = doc[i];
        const std::string where = path + ": keyframe " + std::to_string(i);
        if (!k.is_object()) throw error(where + " is not an object");
        const bool has_frame = k.contains("frame"), has_time = k.contains("time");
        if (has_frame == has_time) throw error(where + ": needs exactly one of \"frame\" and \"time\"");
        if (i == 0) p.by_time = has_time;
        else if (p.by_time != has_time) throw error(where + ": mixes \"frame\" and \"time\" keyframes");
        camera_keyframe key;
        for (const auto& [name, v] : k.items()) {
            if (name == "frame" || name == "time") key.at = number(v, name.c_str(), where);
            else if (name == "azimuth") key.azimuth = number(v, "azimuth", where);
            else if (name == "elevation") key.elevation = number(v, "elevation", where);
            else if (name == "distance") key.distance = number(v, "distance", where);
            else if (name == "fov") key.fov = number(v, "fov", where);
            else if (name == "roll") key.roll = number(v, "roll", where);
            else if (name == "zoom") key.zoom = number(v, "zoom", where);
            else if (name == "focus") {
                if (!v.is_array() || v.size() != 3) throw error(where + ": \"focus\" is not [x, y, z]");
                key.focus = std::array<double, 3>{number(v[0], "focus", where), number(v[1], "focus", where), number(v[2], "focus", where)};
            } else if (name == "tf") {
                if (!v.is_string() || v.get<std::string>().empty()) throw error(where + ": \"tf\" is not a preset name or a file");
                key.tf = v.get<std::string>();
            } else if (name == "opacity_scale") {
                key.opacity_scale = number(v, "opacity_scale", where);
                if (*key.opacity_scale < 0) throw error(where + ": \"opacity_scale\" must not be negative");
            } else {
                throw error(where + ": unknown key \"" + name +
                            "\" (expected frame or time, azimuth, elevation, distance, fov, roll, zoom, focus, tf, opacity_scale)");
            }
        }
        if (key.distance && !(*key.distance > 0)) throw error(where + ": \"distance\" must be positive");
        if (key.zoom && !(*key.zoom > 0)) throw error(where + ": \"zoom\" must be positive");
        if (key.fov && !(*key.fov > 0 && *key.fov < 180)) throw error(where + ": \"fov\" must lie in (0, 180)");
        if (!p.keys.empty() && !(key.at > p.keys.back().at))
            throw error(where + ": its " + (p.by_time ? "time" : "frame") + " is not after the previous keyframe's");
        p.keys.push_back(std::move(key));
    }
    return p;
}

std::string keyframe_tf_source(const std::filesystem::path& path_file, const std::string& tf) {
    std::error_code ec;
    const std::filesystem::path beside = path_file.parent_path() / tf;
    if (std::filesystem::path(tf).is_relative() && std::filesystem::is_regular_file(beside, ec)) return beside.string();
    return tf;
}

bool camera_path::changes_tf() const {
    return std::any_of(keys.begin(), keys.end(), [](const camera_keyframe& k) { return k.tf || k.opacity_scale; });
}

camera_path place_on_steps(const camera_path& by_time, const std::vector<double>& times, const std::string& file) {
    camera_path p = by_time;
    p.by_time = false;
    for (std::size_t k = 0; k < p.keys.size(); ++k) {
        const double t = by_time.keys[k].at;
        char at[64];
        std::snprintf(at, sizeof at, "%g", t);
        const std::string where = file + ": keyframe " + std::to_string(k) + " (\"time\": " + at + ")";
        if (times.empty())
            throw error(where + ": the series has no physical times; place keyframes with \"frame\"");
        if (!(t >= times.front() && t <= times.back())) {
            char span[96];
            std::snprintf(span, sizeof span, "%g .. %g", times.front(), times.back());
            throw error(where + ": outside the series' times " + span);
        }
        const std::size_t i = static_cast<std::size_t>(std::upper_bound(times.begin(), times.end(), t) - times.begin());
        if (i >= times.size()) {
            p.keys[k].at = static_cast<double>(times.size() - 1);
        } else {  // times[i - 1] <= t < times[i]
            const double t0 = times[i - 1], t1 = times[i];
            p.keys[k].at = static_cast<double>(i - 1) + (t - t0) / (t1 - t0);
        }
    }
    return p;
}

camera_path orbit_path(const camera_params& base, double deg_per_frame, int last_frame) {
    camera_path p;
    camera_keyframe a, b;
    a.at = 0;
    a.azimuth = base.azimuth_deg;
    b.at = std::max(1, last_frame);
    b.azimuth = base.azimuth_deg + deg_per_frame * b.at;
    p.keys = {a, b};
    return p;
}

double spline(const std::vector<double>& x, const std::vector<double>& v, double t) {
    const std::size_t n = x.size();
    if (n == 0) return 0;
    if (n == 1 || t <= x.front()) return v.front();
    if (t >= x.back()) return v.back();
    const std::size_t i = static_cast<std::size_t>(std::upper_bound(x.begin(), x.end(), t) - x.begin()) - 1;
    // Tangents: the slope between the neighbours (a Catmull-Rom spline for uneven spacing),
    // one-sided at the ends; with two keyframes the curve is the straight line between them.
    auto tangent = [&](std::size_t k) {
        if (k == 0) return (v[1] - v[0]) / (x[1] - x[0]);
        if (k == n - 1) return (v[n - 1] - v[n - 2]) / (x[n - 1] - x[n - 2]);
        return (v[k + 1] - v[k - 1]) / (x[k + 1] - x[k - 1]);
    };
    const double h = x[i + 1] - x[i], s = (t - x[i]) / h;
    const double s2 = s * s, s3 = s2 * s;
    return (2 * s3 - 3 * s2 + 1) * v[i] + (s3 - 2 * s2 + s) * h * tangent(i) + (-2 * s3 + 3 * s2) * v[i + 1] +
           (s3 - s2) * h * tangent(i + 1);
}

camera_params camera_at(const camera_path& path, const camera_params& base, double at) {
    camera_params p = base;
    auto follow = [&](auto get, double& out) {
        std::vector<double> x, v;
        for (const auto& k : path.keys)
            if (const auto val = get(k)) {
                x.push_back(k.at);
                v.push_back(*val);
            }
        if (!x.empty()) out = spline(x, v, at);
    };
    follow([](const camera_keyframe& k) { return k.azimuth; }, p.azimuth_deg);
    follow([](const camera_keyframe& k) { return k.elevation; }, p.elevation_deg);
    follow([](const camera_keyframe& k) { return k.distance; }, p.distance);
    follow([](const camera_keyframe& k) { return k.fov; }, p.fov_deg);
    follow([](const camera_keyframe& k) { return k.roll; }, p.roll_deg);
    follow([](const camera_keyframe& k) { return k.zoom; }, p.zoom);
    for (int a = 0; a < 3; ++a) {
        bool any = false;
        for (const auto& k : path.keys) any = any || k.focus.has_value();
        if (!any) break;
        double f = p.focus ? (*p.focus)[static_cast<std::size_t>(a)] : 0.0;
        follow([a](const camera_keyframe& k) { return k.focus ? std::optional<double>((*k.focus)[static_cast<std::size_t>(a)]) : std::nullopt; }, f);
        if (!p.focus) p.focus = std::array<double, 3>{0, 0, 0};
        (*p.focus)[static_cast<std::size_t>(a)] = f;
    }
    // Splines may overshoot between keyframes; keep the values a camera accepts.
    p.distance = std::max(p.distance, 1e-6);
    p.zoom = std::max(p.zoom, 1e-6);
    p.fov_deg = std::clamp(p.fov_deg, 1e-3, 179.0);
    return p;
}

}  // namespace tvvr::render
