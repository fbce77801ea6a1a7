// libFuzzer target: the live view's request rules (serve/rules.hpp) on arbitrary Host, Origin,
// request-target and token texts never crash, and whatever they let in is what the rules say:
// a route never holds ".." or a percent escape, a Host let in names this server with its port,
// an Origin let in is http:// and the Host's own authority, a token taken is 1 to 256 unreserved
// characters that then authenticate.
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <string>
#include <string_view>

#include "serve/rules.hpp"

namespace {

void check(bool ok) {
    if (!ok) std::abort();
}

bool unreserved(char c) {
    return (c >= 'A' && c <= 'Z') || (c >= 'a' && c <= 'z') || (c >= '0' && c <= '9') || c == '-' || c == '.' || c == '_' ||
           c == '~';
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
    using namespace tvvr::serve;
    // Four fields, one a line: Host, Origin, the request target, a token.
    std::string_view in(reinterpret_cast<const char*>(data), size), field[4];
    for (auto& f : field) {
        const auto nl = in.find('\n');
        f = in.substr(0, nl);
        in = nl == std::string_view::npos ? std::string_view{} : in.substr(nl + 1);
    }
    const std::string_view host = field[0], origin = field[1], target = field[2], token = field[3];

    const route r = match_route(target);
    if (r.kind != route_kind::not_found) {
        check(r.path.find("..") == std::string_view::npos && r.path.find('%') == std::string_view::npos);
        check(r.path.starts_with("/"));
    }
    if (r.kind == route_kind::frame_png) check(r.step >= 0 && r.path.starts_with("/frames/") && r.path.ends_with(".png"));
    (void)query_param(target, "token");

    if (const auto a = parse_authority(host)) {
        check(!a->host.empty());
        for (const char c : a->host) check(!(c >= 'A' && c <= 'Z'));
    }
    for (const char* bound : {"127.0.0.1", "::1", "0.0.0.0", "::", "192.168.1.5"}) {
        if (!host_ok(host, bound, 8080)) continue;
        const auto a = parse_authority(host);
        check(a && a->port == 8080);
        const bool loopback_name = a->host == "localhost" || a->host == "127.0.0.1" || a->host == "::1";
        const std::string_view b = bound;
        if (b == "127.0.0.1" || b == "::1") check(loopback_name);
        else if (b == "192.168.1.5") check(loopback_name || a->host == "192.168.1.5");
        else check(loopback_name || a->numeric);
    }

    if (!origin.empty() && origin_ok(origin, host)) {
        check(origin.size() > 7);
        std::string scheme(origin.substr(0, 7));
        for (char& c : scheme) c = (c >= 'A' && c <= 'Z') ? static_cast<char>(c - 'A' + 'a') : c;
        check(scheme == "http://");
        const auto o = parse_authority(origin.substr(7)), h = parse_authority(host);
        check(o && h && *o == *h);
    }

    if (token_problem(token).empty()) {
        check(!token.empty() && token.size() <= 256);
        for (const char c : token) check(unreserved(c));
        check(token_ok(token, "/?token=" + std::string(token), ""));
        check(token_ok(token, "/", "Bearer " + std::string(token)));
    }
    (void)token_ok(token, target, origin);
    return 0;
}
