// The live view's request rules as pure functions: which fixed route a URL names, the token
// check, the listen address. No path from a URL ever reaches the file system: a URL either
// equals one of the fixed routes or names a frame by its number.
#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <string_view>

namespace tvvr::serve {

enum class route_kind {
    asset,       // the page: "/", "/app.js", "/style.css" (compiled into the binary)
    api_run,     // /api/run
    api_frames,  // /api/frames
    frame_png,   // /frames/N.png, N the series step of a frame done
    latest_png,  // /frames/latest.png
    websocket,   // /ws
    not_found,
};

struct route {
    route_kind kind = route_kind::not_found;
    int step = -1;             // frame_png: the number N
    std::string_view path;     // the path part of the target (before '?')
};

// `target` is the request target as sent ("/frames/12.png?token=ab"). Anything that is not
// exactly one of the routes (percent escapes, dots, extra slashes, a number with a sign or
// more than 9 digits) is not_found.
route match_route(std::string_view target);

// The value of `name` in the target's query, as sent (no decoding: tokens are hex).
std::optional<std::string_view> query_param(std::string_view target, std::string_view name);

// True when `expected` is empty, or the query's token or an "Authorization: Bearer" header
// equals it. Compared in time independent of where they differ.
bool token_ok(std::string_view expected, std::string_view target, std::string_view authorization);

// 32 hex digits from the system's random source.
std::string new_token();

struct listen_address {
    std::string address;
    std::uint16_t port = 0;
    bool loopback = false;
};
// "127.0.0.1:8080", "[::1]:0", "0.0.0.0:0", ":8080" (loopback). Throws tvvr::error naming
// `option` and the text when it is not a numeric address and a port.
listen_address parse_listen(std::string_view text, std::string_view option);

// The URL to print: http://HOST:PORT/ (IPv6 in brackets), with ?token=... when there is one.
std::string page_url(const std::string& address, std::uint16_t port, const std::string& token);

}  // namespace tvvr::serve
