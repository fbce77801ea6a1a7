// The live view's server, for real, on loopback: what it refuses that comes from elsewhere — a
// Host that is not this server (DNS rebinding), an Origin that is not its page's (cross-site
// WebSocket hijacking), a frame file made a link or larger than the limit.
#include <boost/test/unit_test.hpp>

#include <chrono>
#include <fstream>
#include <nlohmann/json.hpp>
#include <thread>

#include <unistd.h>

#include "client.hpp"
#include "fixtures.hpp"
#include "output/frame.hpp"
#include "serve/server.hpp"
#include "server_helpers.hpp"
#include "support/temp_dir.hpp"

using namespace tvvr;
using namespace tvvr::serve;
using namespace tvvr::test::server;

// DNS rebinding: a page of evil.example whose name now resolves to 127.0.0.1 reaches the server
// with "Host: evil.example:PORT". Only this server's names, with its port, are answered; the
// refusal is 421 (Misdirected Request) for HTTP and the WebSocket alike, and a request without a
// Host is 400.
BOOST_AUTO_TEST_CASE(a_request_whose_host_is_not_this_server_is_refused_with_421) {
    warnings w;
    server srv(loopback(), frame_store(two_groups(1), 1 << 20), w.sink());
    const std::uint16_t port = srv.port();
    srv.publish(row(0, 0, 0.0), solid(8, 6, 1, 0, 0));
    BOOST_REQUIRE(eventually([&] { return rows_served(port) == 1; }));
    const std::string p = std::to_string(port);
    for (const std::string& host : std::vector<std::string>{"evil.example:" + p, "evil.example", "127.0.0.1", "127.0.0.1:" + std::to_string(port + 1),
                                    "localhost.evil.example:" + p, "127.0.0.1.evil.example:" + p, "10.0.0.1:" + p,
                                    "[::2]:" + p, "user@127.0.0.1:" + p, "127.0.0.1:" + p + "x", "127.1:" + p, "localhost.:" + p}) {
        for (const char* target : {"/api/run", "/frames/0.png", "/frames/latest.png", "/", "/api/frames"}) {
            const auto r = get_as(port, target, "Host: " + host + "\r\n");
            BOOST_TEST(r.status == 421, host << " " << target << " gave " << r.status);
            BOOST_TEST(r.body.find("settings") == std::string::npos);
            BOOST_TEST(r.header("Content-Type") != "image/png");
        }
        BOOST_TEST(ws_client(port, "/ws", "Host: " + host + "\r\n").status() == 421, host);
    }
    BOOST_TEST(get_as(port, "/api/run", "Host: evil.example:" + p + "\r\n").head.starts_with("HTTP/1.1 421 Misdirected Request\r\n"));
    BOOST_TEST(get_as(port, "/api/run", "").status == 400);  // no Host at all
    BOOST_TEST(raw_request(port, "GET /api/run HTTP/1.0\r\n\r\n").status == 400);
    // The names of this server, with its port, in any case; and the page's own requests.
    for (const std::string& host : std::vector<std::string>{"127.0.0.1:" + p, "localhost:" + p, "LocalHost:" + p, "[::1]:" + p, "[0:0::1]:" + p})
        BOOST_TEST(get_as(port, "/api/run", "Host: " + host + "\r\n").status == 200, host);
    BOOST_TEST(ws_client(port, "/ws", "Host: localhost:" + p + "\r\n").status() == 101);
    BOOST_TEST(w.count() == 0u);
}

// Cross-site WebSocket hijacking: a page of another origin (another port on loopback is another
// origin) opens ws://127.0.0.1:PORT/ws in the user's browser, which sends that page's Origin.
// Only the page's own origin, or none (a client that is not a browser), is let in; any request
// with another Origin is 403, whatever its method.
BOOST_AUTO_TEST_CASE(a_websocket_or_any_request_from_another_origin_is_refused_with_403) {
    warnings w;
    server srv(loopback(), frame_store(two_groups(1), 1 << 20), w.sink());
    const std::uint16_t port = srv.port();
    const std::string p = std::to_string(port);
    srv.publish(row(0, 0, 0.0), solid(8, 6, 1, 0, 0));
    BOOST_REQUIRE(eventually([&] { return rows_served(port) == 1; }));
    for (const std::string& origin : std::vector<std::string>{"http://127.0.0.1:" + std::to_string(port + 1), "http://127.0.0.1", "http://localhost:" + p,
                                      "https://127.0.0.1:" + p, "null", "http://evil.example", "http://127.0.0.1:" + p + "/",
                                      "ws://127.0.0.1:" + p, "http://127.0.0.1:" + p + ".evil.example"}) {
        ws_client ws(port, "/ws", "Origin: " + origin + "\r\n");
        BOOST_TEST(ws.status() == 403, origin);
        BOOST_TEST(get(port, "/api/run", "Origin: " + origin + "\r\n").status == 403, origin);
        BOOST_TEST(get(port, "/frames/0.png", "Origin: " + origin + "\r\n").status == 403, origin);
        for (const char* method : {"POST", "DELETE", "PUT"}) {
            const auto r = raw_request(port, std::string(method) + " /api/run HTTP/1.1\r\n" + host_header(port) + "Origin: " + origin +
                                                 "\r\nContent-Length: 0\r\nConnection: close\r\n\r\n");
            BOOST_TEST(r.status == 403, method << " from " << origin);
        }
    }
    // The page's own origin, in the case a browser sends it, and no Origin: let in.
    ws_client own(port, "/ws", "Origin: http://127.0.0.1:" + p + "\r\n");
    BOOST_TEST(own.status() == 101);
    BOOST_TEST(nlohmann::json::parse(own.next().payload)["type"].get<std::string>() == "rows");
    BOOST_TEST(ws_client(port, "/ws", "Host: localhost:" + p + "\r\nOrigin: http://localhost:" + p + "\r\n").status() == 101);
    BOOST_TEST(ws_client(port, "/ws").status() == 101);
    BOOST_TEST(get(port, "/api/run", "Origin: http://127.0.0.1:" + p + "\r\n").status == 200);
    // The own origin does not make another method allowed: GET only, as before.
    const auto post = raw_request(port, "POST /api/run HTTP/1.1\r\n" + host_header(port) + "Origin: http://127.0.0.1:" + p +
                                            "\r\nContent-Length: 0\r\nConnection: close\r\n\r\n");
    BOOST_TEST(post.status == 405);
    BOOST_TEST(w.count() == 0u);
}

// A frame file that is made a link after the run wrote it (to a secret outside the directory) is
// not served, nor pushed, and the server serves on; so is one larger than the limit (a sparse
// 40 GiB file costs nothing to make and would end the server if it were read whole).
BOOST_AUTO_TEST_CASE(a_frame_file_made_a_link_or_larger_than_the_limit_fails_its_own_request_only) {
    tvvr::test::temp_dir dir;
    std::filesystem::create_directories(dir / "frames");
    std::ofstream(dir / "secret.txt") << "root:x:0:0 secret";
    run_info info = two_groups(4);
    info.frames_dir = dir / "frames";
    info.png_files = true;
    for (int f = 0; f < 4; ++f) output::write_png(dir / "frames" / output::frame_name(f, output::format::png), solid(8, 6, 0, 1, 0), {0, 0, 0});
    warnings w;
    server srv(loopback(), frame_store(info, 1 << 20), w.sink());
    const std::uint16_t port = srv.port();
    for (int f = 0; f < 4; ++f) srv.publish(row(f, 0, f), solid(8, 6, 1, 0, 0));  // nobody connected: left in the files
    BOOST_REQUIRE(eventually([&] { return rows_served(port) == 4; }));
    BOOST_TEST(get(port, "/frames/1.png").status == 200);  // read, and cached: the next two are not
    const auto f2 = dir / "frames" / output::frame_name(2, output::format::png);
    std::filesystem::remove(f2);
    std::filesystem::create_symlink(dir / "secret.txt", f2);
    const auto f3 = dir / "frames" / output::frame_name(3, output::format::png);
    BOOST_REQUIRE(::truncate(f3.c_str(), 40ll << 30) == 0);
    const auto linked = get(port, "/frames/2.png");
    BOOST_TEST(linked.status == 500);
    BOOST_TEST(linked.body.find("root:") == std::string::npos);
    BOOST_TEST(linked.body.find("symbolic link") != std::string::npos, linked.body);
    const auto huge = get(port, "/frames/3.png");
    BOOST_TEST(huge.status == 500);
    BOOST_TEST(huge.body.find("42949672960 bytes, more than the 128 MiB") != std::string::npos, huge.body);
    const auto latest = get(port, "/frames/latest.png");  // frame 3, the newest
    BOOST_TEST(latest.status == 500);
    // A WebSocket opened now is not pushed the newest frame it cannot read, and the server goes on.
    ws_client ws(port, "/ws");
    BOOST_REQUIRE(ws.status() == 101);
    BOOST_TEST(nlohmann::json::parse(ws.next().payload)["type"].get<std::string>() == "rows");
    srv.publish(row(4, 0, 4), {});
    BOOST_TEST(nlohmann::json::parse(ws.next().payload)["from"].get<int>() == 4);  // rows, no frame between
    const auto first = get(port, "/frames/0.png");
    BOOST_TEST(first.status == 200);
    BOOST_TEST(pixels_of_png(first.body)[1] == 255);  // the file's green
    BOOST_TEST(!srv.failed());
    BOOST_TEST(w.count() == 0u);
}
