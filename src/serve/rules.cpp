// Routes, tokens, Host and Origin checks and the listen address of the live view (see rules.hpp).
#include "serve/rules.hpp"

#include <array>
#include <charconv>
#include <random>

#include <asio/ip/address.hpp>

#include "common/error.hpp"

namespace tvvr::serve {

namespace {
bool all_digits(std::string_view s) {
    if (s.empty() || s.size() > 9) return false;
    for (char c : s)
        if (c < '0' || c > '9') return false;
    return true;
}
}  // namespace

route match_route(std::string_view target) {
    route r;
    r.path = target.substr(0, target.find('?'));
    const std::string_view p = r.path;
    if (p == "/" || p == "/app.js" || p == "/style.css" || p == "/explore.js") {
        r.kind = route_kind::asset;
    } else if (p == "/api/run") {
        r.kind = route_kind::api_run;
    } else if (p == "/api/frames") {
        r.kind = route_kind::api_frames;
    } else if (p == "/frames/latest.png") {
        r.kind = route_kind::latest_png;
    } else if (p == "/api/explore") {
        r.kind = route_kind::api_explore;
    } else if (p == "/api/view") {
        r.kind = route_kind::api_view;
    } else if (p == "/api/keyframes") {
        r.kind = route_kind::api_keyframes;
    } else if (p == "/api/camera-path") {
        r.kind = route_kind::api_camera_path;
    } else if (p == "/ws") {
        r.kind = route_kind::websocket;
    } else if (p.starts_with("/frames/") && p.ends_with(".png")) {
        const std::string_view n = p.substr(8, p.size() - 8 - 4);
        if (all_digits(n)) {
            r.kind = route_kind::frame_png;
            std::from_chars(n.data(), n.data() + n.size(), r.step);
        }
    }
    return r;
}

std::optional<std::string_view> query_param(std::string_view target, std::string_view name) {
    const auto q = target.find('?');
    if (q == std::string_view::npos) return std::nullopt;
    std::string_view rest = target.substr(q + 1);
    while (!rest.empty()) {
        const auto amp = rest.find('&');
        const std::string_view pair = rest.substr(0, amp);
        const auto eq = pair.find('=');
        if (pair.substr(0, eq) == name) return eq == std::string_view::npos ? std::string_view{} : pair.substr(eq + 1);
        if (amp == std::string_view::npos) break;
        rest = rest.substr(amp + 1);
    }
    return std::nullopt;
}

namespace {
// Equal strings of equal length, in time that depends only on the length.
bool same(std::string_view a, std::string_view b) {
    if (a.size() != b.size()) return false;
    unsigned diff = 0;
    for (std::size_t i = 0; i < a.size(); ++i) diff |= static_cast<unsigned char>(a[i]) ^ static_cast<unsigned char>(b[i]);
    return diff == 0;
}
}  // namespace

bool token_ok(std::string_view expected, std::string_view target, std::string_view authorization) {
    if (expected.empty()) return true;
    if (const auto t = query_param(target, "token"); t && same(*t, expected)) return true;
    constexpr std::string_view bearer = "Bearer ";
    return authorization.starts_with(bearer) && same(authorization.substr(bearer.size()), expected);
}

std::string new_token() {
    std::random_device rd;  // getrandom(2) on Linux
    constexpr char hex[] = "0123456789abcdef";
    std::string out;
    for (int i = 0; i < 4; ++i) {
        std::uint32_t v = rd();
        for (int k = 0; k < 8; ++k, v >>= 4) out += hex[v & 15];
    }
    return out;
}

std::string token_problem(std::string_view token) {
    if (token.empty()) return "may not be empty";
    if (token.size() > 256) return "is longer than 256 characters";
    for (const char c : token) {
        const bool unreserved = (c >= 'A' && c <= 'Z') || (c >= 'a' && c <= 'z') || (c >= '0' && c <= '9') || c == '-' ||
                                c == '.' || c == '_' || c == '~';
        if (!unreserved) return "may hold only the characters A-Z a-z 0-9 - . _ ~ (a URL carries them as they are)";
    }
    return {};
}

std::optional<authority> parse_authority(std::string_view text) {
    authority out;
    std::string_view host = text, port;
    if (text.starts_with('[')) {
        const auto close = text.find(']');
        if (close == std::string_view::npos) return std::nullopt;
        host = text.substr(1, close - 1);
        const std::string_view rest = text.substr(close + 1);
        if (!rest.empty()) {
            if (rest.front() != ':') return std::nullopt;
            port = rest.substr(1);
            if (port.empty()) return std::nullopt;
        }
        asio::error_code ec;
        const auto a = asio::ip::make_address_v6(std::string(host), ec);
        if (ec) return std::nullopt;
        out.host = a.to_string();
        out.numeric = true;
    } else {
        if (const auto colon = text.find(':'); colon != std::string_view::npos) {
            host = text.substr(0, colon);
            port = text.substr(colon + 1);
            if (port.empty()) return std::nullopt;
        }
        if (host.empty()) return std::nullopt;
        for (const char c : host) {
            const bool ok = (c >= 'A' && c <= 'Z') || (c >= 'a' && c <= 'z') || (c >= '0' && c <= '9') || c == '-' || c == '.';
            if (!ok) return std::nullopt;  // '@' (user info), '/', '%', a space, a second ':'
            out.host += static_cast<char>(c >= 'A' && c <= 'Z' ? c - 'A' + 'a' : c);
        }
        asio::error_code ec;
        const auto a = asio::ip::make_address_v4(out.host, ec);
        if (!ec) {
            out.host = a.to_string();
            out.numeric = true;
        }
    }
    if (!port.empty()) {
        unsigned v = 0;
        const auto [end, ec] = std::from_chars(port.data(), port.data() + port.size(), v);
        if (ec != std::errc{} || end != port.data() + port.size() || v > 65535 || port.size() > 5) return std::nullopt;
        out.port = static_cast<std::uint16_t>(v);
    }
    return out;
}

bool host_ok(std::string_view host_header, std::string_view bound_address, std::uint16_t port) {
    const auto a = parse_authority(host_header);
    if (!a || a->port != port) return false;
    if (a->host == "localhost" || a->host == "127.0.0.1" || a->host == "::1") return true;
    asio::error_code ec;
    const auto bound = asio::ip::make_address(std::string(bound_address), ec);
    if (ec) return false;
    if (bound.is_unspecified()) return a->numeric;
    return a->numeric && a->host == bound.to_string();
}

bool origin_ok(std::string_view origin_header, std::string_view host_header) {
    if (origin_header.empty()) return true;
    constexpr std::string_view http = "http://";
    if (origin_header.size() < http.size()) return false;
    for (std::size_t i = 0; i < http.size(); ++i) {
        const char c = origin_header[i];
        if ((c >= 'A' && c <= 'Z' ? c - 'A' + 'a' : c) != http[i]) return false;
    }
    const auto origin = parse_authority(origin_header.substr(http.size()));
    const auto host = parse_authority(host_header);
    return origin && host && *origin == *host;
}

listen_address parse_listen(std::string_view text, std::string_view option) {
    auto bad = [&](const std::string& why) -> tvvr::error {
        return tvvr::error(std::string(option) + " '" + std::string(text) + "': " + why);
    };
    const auto colon = text.rfind(':');
    if (colon == std::string_view::npos) throw bad("expected ADDRESS:PORT, e.g. 127.0.0.1:0");
    std::string_view host = text.substr(0, colon);
    const std::string_view port = text.substr(colon + 1);
    if (host.size() >= 2 && host.front() == '[' && host.back() == ']') host = host.substr(1, host.size() - 2);
    listen_address out;
    out.address = host.empty() ? "127.0.0.1" : std::string(host);
    unsigned v = 0;
    const auto [end, ec] = std::from_chars(port.data(), port.data() + port.size(), v);
    if (port.empty() || ec != std::errc{} || end != port.data() + port.size() || v > 65535)
        throw bad("the port must be a number from 0 to 65535 (0: a free port)");
    out.port = static_cast<std::uint16_t>(v);
    asio::error_code aec;
    const asio::ip::address a = asio::ip::make_address(out.address, aec);
    if (aec) throw bad("'" + out.address + "' is not a numeric IPv4 or IPv6 address");
    out.loopback = a.is_loopback();
    return out;
}

std::string page_url(const std::string& address, std::uint16_t port, const std::string& token) {
    const bool v6 = address.find(':') != std::string::npos;
    std::string url = "http://" + (v6 ? "[" + address + "]" : address) + ":" + std::to_string(port) + "/";
    if (!token.empty()) url += "?token=" + token;
    return url;
}

}  // namespace tvvr::serve
