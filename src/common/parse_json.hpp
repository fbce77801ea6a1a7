// Parsing untrusted JSON with a nesting limit: nlohmann::json copies and compares documents
// recursively, so a deeply nested input (100 000 '[') would overflow the stack after parsing.
#pragma once

#include <string>
#include <string_view>

#include <nlohmann/json.hpp>

#include "common/error.hpp"

namespace tvvr {

// No file tvvr reads as JSON (colour maps, bricked indexes) nests deeper than a few levels.
inline constexpr int max_json_depth = 64;

// Parses `text`; throws tvvr::error "NAME: not valid JSON: ..." for a syntax error or a number
// out of range, and "NAME: JSON nested deeper than 64 levels" as soon as the parser reaches
// that depth, before the document is built.
inline nlohmann::json parse_json(std::string_view text, const std::string& name) {
    const nlohmann::json::parser_callback_t depth_guard = [&name](int depth, nlohmann::json::parse_event_t event,
                                                                  nlohmann::json&) {
        if ((event == nlohmann::json::parse_event_t::object_start || event == nlohmann::json::parse_event_t::array_start) &&
            depth >= max_json_depth)
            throw error(name + ": JSON nested deeper than " + std::to_string(max_json_depth) + " levels (the limit)");
        return true;
    };
    try {
        return nlohmann::json::parse(text, depth_guard);
    } catch (const nlohmann::json::exception& e) {
        // Not only parse_error: a number too large for a double (1e999) is an out_of_range.
        throw error(name + ": not valid JSON: " + e.what());
    }
}

}  // namespace tvvr
