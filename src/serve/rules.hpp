// The live view's request rules as pure functions: which fixed route a URL names, the token
// check, the Host and Origin checks, the listen address. No path from a URL ever reaches the
// file system: a URL either equals one of the fixed routes or names a frame by its number.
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
    // tvvr explore only (404 elsewhere):
    api_explore,      // /api/explore: the series' steps and times, the maps, the current view
    api_view,         // /api/view?step=...: a view rendered on demand, image/png
    api_keyframes,    // /api/keyframes: GET lists, POST keeps the current view, DELETE clears
    api_camera_path,  // /api/camera-path: the kept views as camera-path JSON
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

// Why `token` cannot be a --serve-token, or empty when it can: it goes into the printed URL and
// is compared as sent (nothing is percent-decoded), so it is 1 to 256 of the characters a URL
// carries as they are (RFC 3986's unreserved: A-Z a-z 0-9 - . _ ~). The text is not echoed:
// it may hold control characters.
std::string token_problem(std::string_view token);

// The host and port of a Host header's value or of an origin's authority ("localhost:8080",
// "[::1]:8080", "127.0.0.1"). The host is lower case, an IPv6 address without its brackets, a
// numeric address in its canonical form; no port means 80 (http's). Nothing for text that is
// not a host (an empty name, a bad port, user info, a path).
struct authority {
    std::string host;
    std::uint16_t port = 80;
    bool numeric = false;  // an IPv4 or IPv6 address, not a name
    bool operator==(const authority&) const = default;
};
std::optional<authority> parse_authority(std::string_view text);

// Whether a request's Host header names this server, which defeats DNS rebinding (a page of
// another name whose name now resolves to this machine sends that name): `localhost`,
// `127.0.0.1`, `[::1]` or the bound address, each with the bound port. With a wildcard bind
// (0.0.0.0 or ::) any numeric address is the bound address: a browser sends an address as Host
// only when its page was loaded from that address, that is, from this server.
bool host_ok(std::string_view host_header, std::string_view bound_address, std::uint16_t port);

// Whether a request's Origin header lets it in, which defeats cross-site WebSocket hijacking:
// no Origin (a client that is not a browser: browsers send one on every WebSocket handshake
// and every POST or DELETE), or http://HOST[:PORT] naming the same host and port as the
// request's Host (checked by host_ok before): the page's own origin. "null", another scheme,
// another host or another port are refused.
bool origin_ok(std::string_view origin_header, std::string_view host_header);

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
