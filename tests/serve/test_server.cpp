// The live view's server, for real, on loopback: every endpoint, the token, traversal attempts,
// oversized and non-GET requests, idle and never-reading clients, the connection limit, pushes
// over the WebSocket, the end of a run with clients connected, and a server error.
#include <boost/test/unit_test.hpp>

#include <chrono>
#include <fstream>
#include <mutex>
#include <nlohmann/json.hpp>
#include <random>
#include <thread>

#include <sys/stat.h>
#include <unistd.h>

#include "client.hpp"
#include "fixtures.hpp"
#include "metrics/csv.hpp"
#include "output/frame.hpp"
#include "serve/server.hpp"
#include "server_helpers.hpp"
#include "support/temp_dir.hpp"

using namespace tvvr;
using namespace tvvr::serve;
using namespace tvvr::test::server;


BOOST_AUTO_TEST_CASE(every_endpoint_answers_with_the_run_its_rows_and_its_frames) {
    warnings w;
    server srv(loopback(), frame_store(two_groups(3), 1 << 20), w.sink());
    BOOST_TEST(srv.url() == "http://127.0.0.1:" + std::to_string(srv.port()) + "/");
    const auto red = solid(8, 6, 1, 0, 0), blue = solid(8, 6, 0, 0, 1);
    const std::uint16_t port = srv.port();
    // The server has taken the first before the second comes (else the second replaces it:
    // latest-frame-wins, and frame 0 would never have been encoded).
    srv.publish(row(0, 0, 0.0), red);
    BOOST_REQUIRE(eventually([&] { return rows_served(port) == 1; }));
    srv.publish(row(1, 1, 0.5), blue);
    BOOST_REQUIRE(eventually([&] { return rows_served(port) == 2; }));

    const auto page = get(port, "/");
    BOOST_TEST(page.status == 200);
    BOOST_TEST(page.header("Content-Type").starts_with("text/html"));
    BOOST_TEST(page.body.find("<canvas id=\"timeline\"") != std::string::npos);
    BOOST_TEST(get(port, "/app.js").body.find("drawTimeline") != std::string::npos);
    BOOST_TEST(get(port, "/style.css").status == 200);

    const auto run = nlohmann::json::parse(get(port, "/api/run").body);
    BOOST_TEST(run["frames_total"].get<int>() == 3);
    BOOST_TEST(run["frames_done"].get<int>() == 2);
    BOOST_TEST(run["groups"].get<int>() == 2);
    BOOST_TEST(run["settings"][1][0].get<std::string>() == "L");
    BOOST_TEST(!run["finished"].get<bool>());

    const auto frames = nlohmann::json::parse(get(port, "/api/frames").body);
    BOOST_TEST(frames["columns"].size() == metrics::frame_csv_columns().size());
    BOOST_TEST(frames["rows"][1][0].get<int>() == 1);
    BOOST_TEST(frames["rows"][1][1].get<int>() == 1);
    BOOST_TEST(frames["rows"][1][4].get<double>() == 0.75);  // distributed_s
    BOOST_TEST(nlohmann::json::parse(get(port, "/api/frames?from=1").body)["rows"].size() == 1u);
    BOOST_TEST(get(port, "/api/frames?from=x").status == 400);

    const auto latest = get(port, "/frames/latest.png");
    BOOST_TEST(latest.status == 200);
    BOOST_TEST(latest.header("Content-Type") == "image/png");
    BOOST_TEST(latest.header("X-Frame-Step") == "1");
    const auto px = pixels_of_png(latest.body);
    BOOST_TEST(px.size() == 8u * 6u * 3u);
    BOOST_TEST((px[0] == 0 && px[1] == 0 && px[2] == 255));  // blue, the newest

    const auto first = get(port, "/frames/0.png");
    BOOST_TEST(first.status == 200);
    BOOST_TEST(pixels_of_png(first.body)[0] == 255);  // red
    BOOST_TEST(get(port, "/frames/2.png").status == 404);  // not done yet
    BOOST_TEST(get(port, "/nothing").status == 404);
    BOOST_TEST(get(port, "/ws").status == 426);
    BOOST_TEST(w.count() == 0u);
}

BOOST_AUTO_TEST_CASE(with_a_token_every_request_without_it_gets_401) {
    warnings w;
    settings s = loopback();
    s.token = "0123456789abcdef0123456789abcdef";
    server srv(s, frame_store(two_groups(1), 1 << 20), w.sink());
    const std::uint16_t port = srv.port();
    BOOST_TEST(srv.url().ends_with("/?token=" + s.token));
    for (const char* target : {"/", "/app.js", "/api/run", "/api/frames", "/frames/latest.png", "/frames/0.png", "/nothing"})
        BOOST_TEST(get(port, target).status == 401, target);
    BOOST_TEST(get(port, "/?token=wrong").status == 401);
    BOOST_TEST(get(port, "/", "Authorization: Bearer wrong\r\n").status == 401);
    BOOST_TEST(get(port, "/?token=" + s.token).status == 200);
    BOOST_TEST(get(port, "/api/run", "Authorization: Bearer " + s.token + "\r\n").status == 200);
    BOOST_TEST(ws_client(port, "/ws").status() == 401);
    BOOST_TEST(ws_client(port, "/ws?token=" + s.token).status() == 101);
}

BOOST_AUTO_TEST_CASE(no_url_reaches_the_file_system) {
    tvvr::test::temp_dir dir;
    std::ofstream(dir / "secret.txt") << "root:x:0:0 secret";
    std::filesystem::create_directories(dir / "frames");
    std::ofstream(dir / "frames" / "secret.png") << "root:x:0:0 secret";
    run_info info = two_groups(1);
    info.frames_dir = dir / "frames";
    info.png_files = true;
    warnings w;
    server srv(loopback(), frame_store(info, 1 << 20), w.sink());
    const std::uint16_t port = srv.port();
    for (const char* target :
         {"/frames/../../etc/passwd", "/frames/%2e%2e/%2e%2e/etc/passwd", "/frames/..%2F..%2Fetc%2Fpasswd", "/../secret.txt",
          "/frames/../secret.txt", "/frames/secret.png", "/frames/%2e%2e%2fsecret.txt", "/%2e%2e/%2e%2e/etc/passwd",
          "/frames/..%252f..%252fetc%252fpasswd", "/frames/0.png/../../secret.txt", "//etc/passwd", "/etc/passwd",
          "/frames/%30.png", "/frames/0.png%00.txt", "/app.js/../../secret.txt", "/.%2e/secret.txt"}) {
        const auto r = get(port, target);
        BOOST_TEST((r.status == 404 || r.status == 400), target << " gave " << r.status);
        BOOST_TEST(r.body.find("root:") == std::string::npos, target);
    }
}

BOOST_AUTO_TEST_CASE(only_get_is_answered) {
    warnings w;
    server srv(loopback(), frame_store(two_groups(1), 1 << 20), w.sink());
    for (const char* method : {"POST", "PUT", "DELETE", "HEAD", "OPTIONS", "PATCH"}) {
        const auto r = raw_request(srv.port(), std::string(method) + " / HTTP/1.1\r\n" + host_header(srv.port()) + "Content-Length: 0\r\nConnection: close\r\n\r\n");
        BOOST_TEST(r.status == 405, method << " gave " << r.status);
        if (r.status == 405) BOOST_TEST(r.header("Allow") == "GET");
    }
    // A body is refused whatever the method.
    const auto body = raw_request(srv.port(), "POST /api/run HTTP/1.1\r\n" + host_header(srv.port()) + "Content-Length: 100000\r\n\r\n" + std::string(100000, 'x'));
    BOOST_TEST((body.status == 405 || body.status == 413 || body.status == 0), body.status);
    BOOST_TEST(get(srv.port(), "/").status == 200);  // and the server serves on
}

BOOST_AUTO_TEST_CASE(oversized_request_lines_and_headers_are_refused) {
    warnings w;
    server srv(loopback(), frame_store(two_groups(1), 1 << 20), w.sink());
    const std::uint16_t port = srv.port();
    const auto long_line = raw_request(port, "GET /" + std::string(20000, 'a') + " HTTP/1.1\r\n" + host_header(port) + "\r\n");
    BOOST_TEST((long_line.status >= 400 || long_line.status == 0), long_line.status);
    BOOST_TEST(long_line.status != 404);  // refused by its size, not looked up
    const auto long_header = raw_request(port, "GET / HTTP/1.1\r\n" + host_header(port) + "X-Big: " + std::string(20000, 'b') + "\r\n\r\n");
    BOOST_TEST((long_header.status >= 400 || long_header.status == 0), long_header.status);
    std::string many = "GET / HTTP/1.1\r\n" + host_header(port);
    for (int i = 0; i < 2000; ++i) many += "X-" + std::to_string(i) + ": yyyyyy\r\n";
    const auto many_headers = raw_request(port, many + "\r\n");
    BOOST_TEST((many_headers.status >= 400 || many_headers.status == 0), many_headers.status);
    BOOST_TEST(get(port, "/").status == 200);
}

BOOST_AUTO_TEST_CASE(a_connection_that_sends_nothing_is_closed_after_the_idle_timeout) {
    warnings w;
    server srv(loopback(32, std::chrono::milliseconds(500)), frame_store(two_groups(1), 1 << 20), w.sink());
    tcp_client silent(srv.port());
    // read_all returns when the server closes; with a live connection it would run into the
    // client's 20 s deadline and report that instead.
    asio::error_code ec;
    char c;
    silent.socket().read_some(asio::buffer(&c, 1), ec);
    BOOST_TEST((ec == asio::error::eof || ec == asio::error::connection_reset), ec.message());
    // Half a request is no better than none.
    tcp_client half(srv.port());
    half.send("GET / HTTP/1.1\r\n" + host_header(srv.port()));
    half.socket().read_some(asio::buffer(&c, 1), ec);
    BOOST_TEST((ec == asio::error::eof || ec == asio::error::connection_reset), ec.message());
}

BOOST_AUTO_TEST_CASE(the_connection_after_the_limit_gets_503_until_one_closes) {
    warnings w;
    server srv(loopback(3), frame_store(two_groups(1), 1 << 20), w.sink());
    const std::uint16_t port = srv.port();
    auto a = std::make_unique<ws_client>(port, "/ws");
    ws_client b(port, "/ws"), c(port, "/ws");
    BOOST_TEST(a->status() == 101);
    BOOST_TEST(b.status() == 101);
    BOOST_TEST(c.status() == 101);
    const auto refused = get(port, "/");
    BOOST_TEST(refused.status == 503);
    BOOST_TEST(refused.header("Retry-After") == "1");
    BOOST_TEST(ws_client(port, "/ws").status() == 503);
    a.reset();  // one closes: the next is served
    BOOST_TEST(eventually([&] { return get(port, "/").status == 200; }));
}

BOOST_AUTO_TEST_CASE(a_websocket_gets_the_rows_and_the_newest_frame_pushed) {
    warnings w;
    server srv(loopback(), frame_store(two_groups(2), 1 << 20), w.sink());
    ws_client ws(srv.port(), "/ws");
    BOOST_REQUIRE(ws.status() == 101);
    BOOST_REQUIRE(eventually([&] { return nlohmann::json::parse(get(srv.port(), "/api/run").body)["frames_done"] == 0; }));
    const auto green = solid(8, 6, 0, 1, 0);
    srv.publish(row(0, 0, 0.0), green);
    const auto rows = nlohmann::json::parse(ws.next().payload);
    BOOST_TEST(rows["type"].get<std::string>() == "rows");
    BOOST_TEST(rows["from"].get<int>() == 0);
    BOOST_TEST(rows["rows"][0][0].get<int>() == 0);
    const auto frame = nlohmann::json::parse(ws.next().payload);
    BOOST_TEST(frame["type"].get<std::string>() == "frame");
    BOOST_TEST(frame["step"].get<int>() == 0);
    const auto png = ws.next();
    BOOST_TEST(png.opcode == 2);
    BOOST_TEST(pixels_of_png(png.payload)[1] == 255);
    srv.publish(row(1, 1, 1.0), {});  // a row without an image: rows only
    const auto more = nlohmann::json::parse(ws.next().payload);
    BOOST_TEST(more["from"].get<int>() == 1);
    BOOST_TEST(more["rows"].size() == 1u);
}

BOOST_AUTO_TEST_CASE(a_client_that_never_reads_costs_bounded_memory_and_never_holds_the_producer) {
    warnings w;
    settings s = loopback();
    s.client_buffer_bytes = 256 << 10;
    server srv(s, frame_store(two_groups(100), 8 << 20), w.sink());
    ws_client stalled(srv.port(), "/ws");
    BOOST_REQUIRE(stalled.status() == 101);
    int rcv = 4096;
    ::setsockopt(stalled.tcp().socket().native_handle(), SOL_SOCKET, SO_RCVBUF, &rcv, sizeof rcv);
    ws_client reader(srv.port(), "/ws");
    BOOST_REQUIRE(reader.status() == 101);
    // Noise does not compress: each PNG is about 256x256x3 bytes, 100 of them far more than
    // the socket buffers hold.
    std::mt19937 rng(7);
    std::uniform_real_distribution<float> u(0, 1);
    tvvr::image noise(256, 256);
    for (std::size_t i = 0; i < noise.pixels(); ++i) {
        for (int c = 0; c < 3; ++c) noise.rgba[4 * i + static_cast<std::size_t>(c)] = u(rng);
        noise.rgba[4 * i + 3] = 1;
    }
    // Each frame is published once the reader has it, so every one is sent to both clients.
    int rows = 0;
    for (int f = 0; f < 100; ++f) {
        noise.rgba[0] = static_cast<float>(f) / 100.0f;
        srv.publish(row(f, f % 2, f), noise);
        for (;;) {
            const auto m = reader.next();
            if (m.opcode == 2) break;
            const auto j = nlohmann::json::parse(m.payload);
            if (j["type"] == "rows") rows = j["from"].get<int>() + static_cast<int>(j["rows"].size());
        }
    }
    srv.finish();
    for (;;) {
        const auto m = reader.next();
        if (m.opcode == 1 && nlohmann::json::parse(m.payload)["type"] == "finished") break;
    }
    BOOST_TEST(rows == 100);
    const server::stats st = srv.statistics();
    BOOST_TEST(st.most_buffered <= s.client_buffer_bytes + 3 * st.largest_message,
               st.most_buffered << " buffered, limit " << s.client_buffer_bytes << ", messages up to " << st.largest_message);
    BOOST_TEST(st.frames_skipped > 0);  // the stalled client missed frames instead of queueing them
    srv.stop();             // and it does not keep the server from stopping
}

BOOST_AUTO_TEST_CASE(a_run_that_ends_with_clients_connected_closes_them_with_going_away) {
    warnings w;
    auto srv = std::make_unique<server>(loopback(), frame_store(two_groups(1), 1 << 20), w.sink());
    const std::uint16_t port = srv->port();
    ws_client ws(port, "/ws");
    BOOST_REQUIRE(ws.status() == 101);
    tcp_client idle(port);  // connected, no request yet
    const auto img = solid(8, 6, 1, 1, 1);
    srv->publish(row(0, 0, 0), img);
    srv->finish();
    std::string last;
    for (;;) {
        const auto m = ws.next();
        if (m.opcode == 1) last = nlohmann::json::parse(m.payload)["type"].get<std::string>();
        if (last == "finished") break;
    }
    BOOST_TEST(nlohmann::json::parse(get(port, "/api/run").body)["finished"].get<bool>());
    srv->stop();
    const auto close = ws.next();
    BOOST_TEST(close.opcode == 8);
    BOOST_TEST(close.close_code() == 1001);
    asio::error_code ec;
    char c;
    idle.socket().read_some(asio::buffer(&c, 1), ec);
    BOOST_TEST((ec == asio::error::eof || ec == asio::error::connection_reset), ec.message());
    srv.reset();
    BOOST_TEST(w.count() == 0u);
    // Nothing listens any more.
    BOOST_CHECK_THROW(tcp_client gone(port), std::exception);
}

BOOST_AUTO_TEST_CASE(a_server_error_ends_the_server_with_one_warning_and_publishing_goes_on) {
    warnings w;
    server_hooks hooks;
    hooks.on_request = [](const std::string& target) {
        if (target == "/boom") throw std::runtime_error("injected failure");
    };
    server srv(loopback(), frame_store(two_groups(100), 1 << 20), w.sink(), hooks);
    BOOST_TEST(get(srv.port(), "/").status == 200);
    ws_client ws(srv.port(), "/ws");
    BOOST_TEST(get(srv.port(), "/boom").status == 0);  // the connection just ends
    BOOST_TEST(eventually([&] { return srv.failed(); }));
    BOOST_TEST(w.count() == 1u);
    BOOST_TEST(w.lines.at(0).find("injected failure") != std::string::npos);
    const auto img = solid(8, 6, 1, 1, 1);
    for (int f = 0; f < 100; ++f) srv.publish(row(f, 0, f), img);  // returns at once: nothing is kept
    srv.finish();
    srv.stop();
    BOOST_TEST(w.count() == 1u);
}

// A frame the run wrote as PNG is that file (as the user will see it, annotations and all), so
// the server sends the file's bytes; a frame with a file and nobody connected is not encoded at
// all, and is made from its file when someone asks. The images published here differ from the
// files on purpose, so the answer shows which one it came from.
BOOST_AUTO_TEST_CASE(a_frame_with_a_file_is_served_from_it_and_encoded_only_for_someone_connected) {
    tvvr::test::temp_dir dir;
    const auto red = solid(8, 6, 1, 0, 0);
    {
        run_info info = two_groups(2);
        info.frames_dir = dir.path();
        info.png_files = true;
        output::write_png(dir / output::frame_name(0, output::format::png), solid(8, 6, 1, 0, 1), {0, 0, 0});
        output::write_png(dir / output::frame_name(1, output::format::png), solid(8, 6, 0, 1, 0), {0, 0, 0});
        warnings w;
        server srv(loopback(), frame_store(info, 1 << 20), w.sink());
        srv.publish(row(0, 0, 0.0), red);  // nobody connected
        BOOST_REQUIRE(eventually([&] { return rows_served(srv.port()) == 1; }));
        const auto latest = get(srv.port(), "/frames/latest.png");
        BOOST_TEST(latest.header("X-Frame-Step") == "0");
        const auto px = pixels_of_png(latest.body);
        BOOST_TEST((px[0] == 255 && px[1] == 0 && px[2] == 255));  // the file's magenta, not the image's red

        ws_client ws(srv.port(), "/ws");
        BOOST_REQUIRE(ws.status() == 101);
        BOOST_TEST(nlohmann::json::parse(ws.next().payload)["type"].get<std::string>() == "rows");
        BOOST_TEST(nlohmann::json::parse(ws.next().payload)["step"].get<int>() == 0);
        ws.next();  // frame 0's PNG
        srv.publish(row(1, 1, 0.5), red);
        BOOST_TEST(nlohmann::json::parse(ws.next().payload)["type"].get<std::string>() == "rows");
        BOOST_TEST(nlohmann::json::parse(ws.next().payload)["step"].get<int>() == 1);
        const auto pushed = pixels_of_png(ws.next().payload);
        BOOST_TEST((pushed[0] == 0 && pushed[1] == 255 && pushed[2] == 0));  // the file's green
        BOOST_TEST(w.count() == 0u);
    }
    {
        // EXR files only: with nobody connected the frame is left in its file and converted on
        // request; the image published was never encoded.
        tvvr::test::temp_dir exr_dir;
        run_info info = two_groups(1);
        info.frames_dir = exr_dir.path();
        info.exr_files = true;
        output::write_exr(exr_dir / output::frame_name(0, output::format::exr), solid(8, 6, 0, 0, 1), {});
        warnings w;
        server srv(loopback(), frame_store(info, 1 << 20), w.sink());
        srv.publish(row(0, 0, 0.0), red);
        BOOST_REQUIRE(eventually([&] { return rows_served(srv.port()) == 1; }));
        const auto frame = get(srv.port(), "/frames/0.png");
        BOOST_TEST(frame.status == 200);
        const auto px = pixels_of_png(frame.body);
        BOOST_TEST((px[0] == 0 && px[1] == 0 && px[2] == 255));  // from the EXR file
        BOOST_TEST(get(srv.port(), "/frames/latest.png").header("X-Frame-Step") == "0");
        BOOST_TEST(w.count() == 0u);
    }
}

// Plain HTTP connections live at most the idle timeout from when they were accepted: one kept
// alive after its answer, and one that asked for a frame and never reads it, are both closed,
// and with a limit of one connection the next request is served only once that happened.
BOOST_AUTO_TEST_CASE(an_http_connection_that_stays_or_never_reads_is_closed_after_the_idle_timeout) {
    warnings w;
    server srv(loopback(1, std::chrono::milliseconds(500)), frame_store(two_groups(1), 1 << 20), w.sink());
    const std::uint16_t port = srv.port();
    {
        tcp_client kept(port);
        kept.send("GET /api/run HTTP/1.1\r\n" + host_header(port) + "\r\n");  // keep-alive: the server may keep it open
        const std::string all = kept.read_all();                // ends when the server closes, not at 20 s
        BOOST_TEST(all.starts_with("HTTP/1.1 200"));
        asio::error_code ec;
        char c;
        kept.socket().read_some(asio::buffer(&c, 1), ec);
        BOOST_TEST((ec == asio::error::eof || ec == asio::error::connection_reset), ec.message());
    }
    // Noise so the PNG is large (about 200 kB) against a 4 kB receive buffer that is never read.
    std::mt19937 rng(3);
    std::uniform_real_distribution<float> u(0, 1);
    tvvr::image noise(256, 256);
    for (std::size_t i = 0; i < noise.pixels(); ++i) {
        for (int c = 0; c < 3; ++c) noise.rgba[4 * i + static_cast<std::size_t>(c)] = u(rng);
        noise.rgba[4 * i + 3] = 1;
    }
    srv.publish(row(0, 0, 0), noise);
    BOOST_REQUIRE(eventually([&] { return rows_served(port) == 1; }));
    BOOST_REQUIRE(eventually([&] { return get(port, "/").status == 200; }));
    tcp_client stalled(port);
    int rcv = 4096;
    ::setsockopt(stalled.socket().native_handle(), SOL_SOCKET, SO_RCVBUF, &rcv, sizeof rcv);
    stalled.send("GET /frames/latest.png HTTP/1.1\r\n" + host_header(port) + "\r\n");
    // The one connection allowed is the stalled one: 503 until the server has closed it.
    BOOST_TEST(eventually([&] { return get(port, "/").status == 200; }));
    const std::string got = stalled.read_all();  // what fitted in the buffers, then the close
    BOOST_TEST(got.size() < 200000u, got.size());
    BOOST_TEST(w.count() == 0u);
}

// A WebSocket that answers no ping is closed after the idle timeout; one that sends more than
// the 4096 bytes a message may have is closed with 1009 (message too big).
BOOST_AUTO_TEST_CASE(a_websocket_that_answers_no_ping_or_sends_too_much_is_closed) {
    warnings w;
    server srv(loopback(1, std::chrono::milliseconds(500)), frame_store(two_groups(1), 1 << 20), w.sink());
    const std::uint16_t port = srv.port();
    {
        tcp_client mute(port);  // the handshake, then nothing: never reads, never answers a ping
        mute.send("GET /ws HTTP/1.1\r\n" + host_header(port) + "Upgrade: websocket\r\nConnection: Upgrade\r\n"
                  "Sec-WebSocket-Key: dGhlIHNhbXBsZSBub25jZQ==\r\nSec-WebSocket-Version: 13\r\n\r\n");
        BOOST_TEST(tvvr::test::parse_response(mute.read_head()).status == 101);
        // With a limit of one, the next connection is served only once the mute one is gone.
        BOOST_TEST(eventually([&] { return get(port, "/").status == 200; }));
    }
    BOOST_REQUIRE(eventually([&] { return get(port, "/").status == 200; }));
    ws_client big(port, "/ws");
    BOOST_REQUIRE(big.status() == 101);
    big.send_text(std::string(5000, 'x'));
    for (;;) {
        const auto m = big.next();
        if (m.opcode != 8) continue;  // the pushes of the run so far
        BOOST_TEST(m.close_code() == 1009);
        break;
    }
    BOOST_TEST(w.count() == 0u);
}

// Frames go out at most once per frame_interval, the newest winning; every row goes out at
// once, and the end of the run sends the last frame without waiting.
BOOST_AUTO_TEST_CASE(frames_go_out_paced_with_the_newest_winning_and_every_row_at_once) {
    auto watch = [](ws_client& ws, std::vector<int>& frames, std::size_t& rows, std::size_t frames_wanted) {
        for (;;) {
            const auto m = ws.next();
            if (m.opcode != 1) continue;
            const auto j = nlohmann::json::parse(m.payload);
            if (j["type"] == "rows") rows = j["from"].get<std::size_t>() + j["rows"].size();
            if (j["type"] == "frame") frames.push_back(j["step"].get<int>());
            if (j["type"] == "finished" || frames.size() == frames_wanted) return;
        }
    };
    const auto img = solid(8, 6, 1, 1, 1);
    {
        // A long interval: the first frame goes out at once, the end sends the last.
        warnings w;
        settings s = loopback();
        s.frame_interval = std::chrono::milliseconds(60000);
        server srv(s, frame_store(two_groups(10), 1 << 20), w.sink());
        ws_client ws(srv.port(), "/ws");
        BOOST_REQUIRE(ws.status() == 101);
        BOOST_REQUIRE(eventually([&] { return nlohmann::json::parse(get(srv.port(), "/api/run").body)["frames_done"] == 0; }));
        std::vector<int> frames;
        std::size_t rows = 0;
        srv.publish(row(0, 0, 0), img);
        watch(ws, frames, rows, 1);  // taken before the next come (else the hand-off merges them)
        for (int f = 1; f < 10; ++f) srv.publish(row(f, f % 2, f), img);
        srv.finish();
        watch(ws, frames, rows, 100);
        BOOST_TEST(rows == 10u);
        BOOST_REQUIRE(!frames.empty());
        BOOST_TEST(frames.front() == 0);
        BOOST_TEST(frames.back() == 9);
        BOOST_TEST(frames.size() < 10u);  // the ones in between were replaced
    }
    {
        // A short one: the frame held back goes out when the interval has passed (its timer),
        // with no other event; the one it replaced never does.
        warnings w;
        settings s = loopback();
        s.frame_interval = std::chrono::milliseconds(300);
        server srv(s, frame_store(two_groups(10), 1 << 20), w.sink());
        ws_client ws(srv.port(), "/ws");
        BOOST_REQUIRE(ws.status() == 101);
        BOOST_REQUIRE(eventually([&] { return nlohmann::json::parse(get(srv.port(), "/api/run").body)["frames_done"] == 0; }));
        std::vector<int> frames;
        std::size_t rows = 0;
        srv.publish(row(0, 0, 0), img);
        watch(ws, frames, rows, 1);
        for (int f = 1; f < 3; ++f) srv.publish(row(f, f % 2, f), img);
        watch(ws, frames, rows, 2);
        BOOST_TEST(rows == 3u);
        BOOST_TEST(frames == (std::vector<int>{0, 2}));
        BOOST_TEST(w.count() == 0u);
    }
}
