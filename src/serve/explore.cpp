// tvvr explore's pure rules: view parameters from a query or JSON, kept views as a camera path.
#include "serve/explore.hpp"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <map>

#include "common/parse_json.hpp"

namespace tvvr::serve {
namespace {

// The shortest text that reads back as the same double.
std::string number_text(double v) {
    char b[64];
    const auto [end, ec] = std::to_chars(b, b + sizeof b, v);
    return ec == std::errc{} ? std::string(b, end) : std::string("0");
}

std::optional<double> finite_number(std::string_view s) {
    double v = 0;
    if (s.empty()) return std::nullopt;
    if (s.front() == '+') s.remove_prefix(1);
    const auto [end, ec] = std::from_chars(s.data(), s.data() + s.size(), v);
    if (ec != std::errc{} || end != s.data() + s.size() || !std::isfinite(v)) return std::nullopt;
    return v;
}

std::optional<int> whole_number(std::string_view s) {
    int v = 0;
    const auto [end, ec] = std::from_chars(s.data(), s.data() + s.size(), v);
    if (s.empty() || ec != std::errc{} || end != s.data() + s.size()) return std::nullopt;
    return v;
}

int hex_digit(char c) {
    if (c >= '0' && c <= '9') return c - '0';
    if (c >= 'a' && c <= 'f') return c - 'a' + 10;
    if (c >= 'A' && c <= 'F') return c - 'A' + 10;
    return -1;
}

// Percent-decoding with '+' as a space; nothing for a broken escape.
std::optional<std::string> url_decode(std::string_view s) {
    std::string out;
    for (std::size_t i = 0; i < s.size(); ++i) {
        if (s[i] == '+') out += ' ';
        else if (s[i] == '%') {
            if (i + 2 >= s.size()) return std::nullopt;
            const int a = hex_digit(s[i + 1]), b = hex_digit(s[i + 2]);
            if (a < 0 || b < 0) return std::nullopt;
            out += static_cast<char>(a * 16 + b);
            i += 2;
        } else out += s[i];
    }
    return out;
}

// The checks every view passes, whichever way it came; empty when it passes.
std::string check_view(const view_params& v, const view_limits& limits) {
    if (v.step < 0 || v.step >= limits.steps)
        return "step " + std::to_string(v.step) + ": the series has steps 0 to " + std::to_string(limits.steps - 1);
    if (!(v.zoom > 0)) return "zoom " + number_text(v.zoom) + ": must be above 0";
    if (!(v.opacity_scale >= 0 && v.opacity_scale <= limits.max_opacity_scale))
        return "opacity_scale " + number_text(v.opacity_scale) + ": expected 0 to " + number_text(limits.max_opacity_scale);
    if (v.range && !(v.range->first < v.range->second && std::isfinite(v.range->second - v.range->first)))
        return "range " + number_text(v.range->first) + "," + number_text(v.range->second) + ": expected LO,HI with LO < HI";
    if (v.width < 1 || v.height < 1 || v.width > limits.max_side || v.height > limits.max_side)
        return "width and height: expected 1 to " + std::to_string(limits.max_side) + ", got " + std::to_string(v.width) + "x" +
               std::to_string(v.height);
    if (static_cast<std::int64_t>(v.width) * v.height > limits.max_pixels)
        return "width x height: at most " + std::to_string(limits.max_pixels) + " pixels, got " + std::to_string(v.width) + "x" +
               std::to_string(v.height);
    if (std::find(limits.tf_names.begin(), limits.tf_names.end(), v.tf) == limits.tf_names.end())
        return "tf: not one of the maps offered (GET /api/explore lists them)";
    return {};
}

view_parse done(view_params v, const view_limits& limits) {
    std::string why = check_view(v, limits);
    if (!why.empty()) return {std::nullopt, std::move(why)};
    return {std::move(v), {}};
}

int nearest_step(const view_limits& limits, double t) {
    int best = 0;
    for (int i = 1; i < static_cast<int>(limits.step_times.size()); ++i)
        if (std::abs(limits.step_times[static_cast<std::size_t>(i)] - t) <
            std::abs(limits.step_times[static_cast<std::size_t>(best)] - t))
            best = i;
    return best;
}

}  // namespace

view_parse parse_view_query(std::string_view target, const view_params& current, const view_limits& limits) {
    view_params v = current;
    const std::size_t q = target.find('?');
    if (q == std::string_view::npos) return done(v, limits);
    std::string_view rest = target.substr(q + 1);
    std::vector<std::string_view> seen;
    while (!rest.empty()) {
        const std::size_t amp = rest.find('&');
        const std::string_view pair = rest.substr(0, amp);
        rest = amp == std::string_view::npos ? std::string_view() : rest.substr(amp + 1);
        if (pair.empty()) continue;
        const std::size_t eq = pair.find('=');
        const std::string_view name = pair.substr(0, eq);
        const std::string_view value = eq == std::string_view::npos ? std::string_view() : pair.substr(eq + 1);
        if (name == "token") continue;
        if (std::find(seen.begin(), seen.end(), name) != seen.end())
            return {std::nullopt, std::string(name) + ": given twice"};
        seen.push_back(name);
        auto bad = [&](const char* expected) {
            return view_parse{std::nullopt, std::string(name) + "=" + std::string(value.substr(0, 64)) + ": expected " + expected};
        };
        if (name == "step") {
            const auto n = whole_number(value);
            if (!n) return bad("a step number");
            v.step = *n;
        } else if (name == "width" || name == "height") {
            const auto n = whole_number(value);
            if (!n) return bad("a whole number of pixels");
            (name == "width" ? v.width : v.height) = *n;
        } else if (name == "azimuth" || name == "elevation" || name == "zoom" || name == "roll" || name == "opacity_scale") {
            const auto x = finite_number(value);
            if (!x) return bad("a finite number");
            if (name == "azimuth") v.azimuth = *x;
            else if (name == "elevation") v.elevation = *x;
            else if (name == "zoom") v.zoom = *x;
            else if (name == "roll") v.roll = *x;
            else v.opacity_scale = *x;
        } else if (name == "range") {
            if (value == "data") {
                v.range.reset();
                continue;
            }
            const std::size_t comma = value.find(',');
            const auto lo = comma == std::string_view::npos ? std::nullopt : finite_number(value.substr(0, comma));
            const auto hi = comma == std::string_view::npos ? std::nullopt : finite_number(value.substr(comma + 1));
            if (!lo || !hi) return bad("LO,HI (finite numbers) or data");
            v.range = std::pair{*lo, *hi};
        } else if (name == "tf") {
            const auto decoded = url_decode(value);
            if (!decoded) return bad("a map's name, percent-encoded");
            v.tf = *decoded;
        } else {
            return {std::nullopt, std::string(name.substr(0, 64)) + ": not a view parameter (step, azimuth, elevation, zoom, roll, "
                                                                    "tf, range, opacity_scale, width, height)"};
        }
    }
    return done(v, limits);
}

std::optional<std::uint64_t> parse_ack_json(std::string_view text) {
    if (text.find("\"got\"") == std::string_view::npos) return std::nullopt;  // a view change: parsed once, as that
    nlohmann::json j;
    try {
        j = parse_json(text, "the acknowledgement");
    } catch (const std::exception&) {
        return std::nullopt;
    }
    if (!j.is_object() || j.size() != 2 || j.value("type", nlohmann::json()) != "got" || !j.contains("ticket") ||
        !j["ticket"].is_number_unsigned())
        return std::nullopt;
    return j["ticket"].get<std::uint64_t>();
}

view_parse parse_view_json(std::string_view text, const view_params& current, const view_limits& limits) {
    view_params v = current;
    nlohmann::json j;
    try {
        j = parse_json(text, "the view");
    } catch (const std::exception& e) {
        return {std::nullopt, e.what()};
    }
    if (!j.is_object()) return {std::nullopt, "the view: expected one JSON object"};
    if (j.contains("step") && j.contains("time")) return {std::nullopt, "the view: give step or time, not both"};
    for (const auto& item : j.items()) {
        const std::string& key = item.key();
        const nlohmann::json& value = item.value();
        auto number = [&](double& out) -> bool {
            if (!value.is_number() || !std::isfinite(value.get<double>())) return false;
            out = value.get<double>();
            return true;
        };
        const std::string bad = key + ": expected ";
        if (key == "type") {
            continue;  // the page's message kind
        } else if (key == "step" || key == "width" || key == "height") {
            if (!value.is_number_integer() || value.get<std::int64_t>() < -1000000000 || value.get<std::int64_t>() > 1000000000)
                return {std::nullopt, bad + "a whole number"};
            const int n = static_cast<int>(value.get<std::int64_t>());
            (key == "step" ? v.step : key == "width" ? v.width : v.height) = n;
        } else if (key == "time") {
            double t = 0;
            if (!number(t)) return {std::nullopt, bad + "a finite number"};
            v.step = nearest_step(limits, t);
        } else if (key == "azimuth" || key == "elevation" || key == "zoom" || key == "roll" || key == "opacity_scale") {
            double x = 0;
            if (!number(x)) return {std::nullopt, bad + "a finite number"};
            (key == "azimuth" ? v.azimuth : key == "elevation" ? v.elevation : key == "zoom" ? v.zoom : key == "roll" ? v.roll
                                                                                                         : v.opacity_scale) = x;
        } else if (key == "range") {
            if (value.is_null()) {
                v.range.reset();
                continue;
            }
            double lo = 0, hi = 0;
            if (!value.is_array() || value.size() != 2 || !value[0].is_number() || !value[1].is_number())
                return {std::nullopt, bad + "[lo, hi] or null"};
            lo = value[0].get<double>();
            hi = value[1].get<double>();
            v.range = std::pair{lo, hi};
        } else if (key == "tf") {
            if (!value.is_string()) return {std::nullopt, bad + "a map's name"};
            v.tf = value.get<std::string>();
        } else {
            return {std::nullopt, key.substr(0, 64) + ": not a view parameter"};
        }
    }
    return done(v, limits);
}

std::string view_json(const view_params& v) {
    nlohmann::json j;
    j["step"] = v.step;
    j["azimuth"] = v.azimuth;
    j["elevation"] = v.elevation;
    j["zoom"] = v.zoom;
    j["roll"] = v.roll;
    j["tf"] = v.tf;
    j["range"] = v.range ? nlohmann::json::array({v.range->first, v.range->second}) : nlohmann::json();
    j["opacity_scale"] = v.opacity_scale;
    j["width"] = v.width;
    j["height"] = v.height;
    return j.dump();
}

std::vector<view_params> path_keys(const std::vector<view_params>& keys) {
    std::map<int, view_params> by_step;
    for (const auto& k : keys) by_step[k.step] = k;  // the later one kept at a step wins
    std::vector<view_params> out;
    for (auto& [step, k] : by_step) out.push_back(k);
    return out;
}

std::string camera_path_json(const std::vector<view_params>& keys) {
    nlohmann::json list = nlohmann::json::array();
    for (const auto& k : path_keys(keys)) {
        nlohmann::json j;
        j["frame"] = k.step;
        j["azimuth"] = k.azimuth;
        j["elevation"] = k.elevation;
        j["zoom"] = k.zoom;
        j["roll"] = k.roll;
        j["tf"] = k.tf;
        j["opacity_scale"] = k.opacity_scale;
        list.push_back(std::move(j));
    }
    nlohmann::json doc;
    doc["keyframes"] = std::move(list);
    return doc.dump(2) + "\n";
}

std::string session_json(const explore_session& session, const view_params& current, std::size_t keyframes) {
    nlohmann::json j;
    j["series"] = session.series;
    j["steps"] = session.limits.steps;
    j["times"] = session.limits.step_times;
    j["physical_times"] = session.physical_times;
    j["tfs"] = session.limits.tf_names;
    j["max_side"] = session.limits.max_side;
    j["data_range"] = {session.data_range.first, session.data_range.second};
    j["view"] = nlohmann::json::parse(view_json(current));
    j["keyframes"] = keyframes;
    j["command"] = render_command(session.command_base, "camera_path.json", current);
    return j.dump();
}

std::string server_timing_header(const view_timing& t) {
    std::string out;
    const std::pair<const char*, double> stages[] = {
        {"wait", t.wait}, {"read", t.read}, {"render", t.render}, {"handoff", t.handoff}, {"encode", t.encode}};
    char b[64];
    for (const auto& [name, ms] : stages) {
        std::snprintf(b, sizeof b, "%s%s;dur=%.3f", out.empty() ? "" : ", ", name, ms);
        out += b;
    }
    return out;
}

std::string pushed_view_json(std::uint64_t ticket, const std::optional<view_params>& view, const view_timing* timing) {
    nlohmann::json j;
    j["type"] = "view";
    j["ticket"] = ticket;
    j["view"] = view ? nlohmann::json::parse(view_json(*view)) : nlohmann::json();
    if (timing)
        j["timing"] = {{"wait", timing->wait}, {"read", timing->read}, {"render", timing->render}, {"handoff", timing->handoff},
                       {"encode", timing->encode}};
    return j.dump();
}

std::string error_json(std::string_view why) {
    nlohmann::json j;
    j["type"] = "error";
    j["error"] = std::string(why);
    // A reader's line may hold bytes that are not UTF-8 (a file name): replaced, not thrown on.
    return j.dump(-1, ' ', false, nlohmann::json::error_handler_t::replace);
}

std::string shell_word(std::string_view w) {
    const bool safe = !w.empty() && std::all_of(w.begin(), w.end(), [](char c) {
        return (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || (c >= '0' && c <= '9') || c == '-' || c == '_' || c == '.' ||
               c == '/' || c == ',' || c == ':' || c == '=' || c == '+';
    });
    if (safe) return std::string(w);
    std::string out = "'";
    for (char c : w) {
        if (c == '\'') out += "'\\''";
        else out += c;
    }
    return out + "'";
}

std::string render_command(const std::string& base, const std::string& path_file, const view_params& current) {
    std::string cmd = base + " --camera-path " + shell_word(path_file);
    if (current.range) cmd += " --range " + number_text(current.range->first) + "," + number_text(current.range->second);
    cmd += " --image " + std::to_string(current.width) + "x" + std::to_string(current.height);
    return cmd;
}

}  // namespace tvvr::serve
