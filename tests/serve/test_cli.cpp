// The live view as the user starts it: the real build/tvvr (TVVR_BUILD_DIR) as a child process,
// `tvvr view` and `tvvr render --serve`, reached over loopback with the test's own clients.
#include <boost/test/unit_test.hpp>

#include <poll.h>
#include <sys/socket.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>

#include <chrono>
#include <nlohmann/json.hpp>
#include <regex>
#include <thread>

#include "child_server.hpp"
#include "client.hpp"
#include "fixtures.hpp"
#include "common/image.hpp"
#include "common/one_line.hpp"
#include "output/frame.hpp"
#include "support/spawn.hpp"
#include "support/temp_dir.hpp"

using tvvr::test::get;
using tvvr::test::port_of;
using tvvr::test::wait_for_url;
using tvvr::test::solid;
using tvvr::test::ws_client;
using tvvr::testing::run_tvvr;

namespace {



}  // namespace

BOOST_AUTO_TEST_CASE(a_non_loopback_bind_gets_a_token_of_its_own_and_every_request_needs_it) {
    tvvr::test::temp_dir tmp;
    std::filesystem::create_directories(tmp / "run");
    tvvr::output::write_png(tmp / "run" / tvvr::output::frame_name(0, tvvr::output::format::png), solid(4, 3, 0, 1, 0), {0, 0, 0});
    std::string url, token;
    int unauthorised = 0, with_query = 0, with_bearer = 0, ws_without = 0, ws_with = 0;
    const auto r = run_tvvr({"view", (tmp / "run").string(), "--serve", "0.0.0.0:0"}, tmp / "err.txt", {}, [&](pid_t pid) {
        url = wait_for_url(tmp / "err.txt", pid);
        const std::uint16_t port = port_of(url);
        if (port != 0) {
            if (const auto p = url.find("?token="); p != std::string::npos) token = url.substr(p + 7);
            unauthorised = get(port, "/frames/latest.png").status;
            with_query = get(port, "/api/run?token=" + token).status;
            with_bearer = get(port, "/frames/latest.png", "Authorization: Bearer " + token + "\r\n").status;
            ws_without = ws_client(port, "/ws").status();
            ws_with = ws_client(port, "/ws?token=" + token).status();
        }
        ::kill(pid, SIGTERM);
    });
    BOOST_TEST(url.starts_with("http://0.0.0.0:"), url);
    BOOST_TEST(std::regex_match(token, std::regex("[0-9a-f]{32}")), token);
    BOOST_TEST(unauthorised == 401);
    BOOST_TEST(with_query == 200);
    BOOST_TEST(with_bearer == 200);
    BOOST_TEST(ws_without == 401);
    BOOST_TEST(ws_with == 101);
    BOOST_TEST(r.status == 0, r.err);
    BOOST_TEST(r.err == "tvvr: live view at " + url + "\n");  // nothing else: no warning
}

BOOST_AUTO_TEST_CASE(loopback_needs_no_token_unless_one_is_given) {
    tvvr::test::temp_dir tmp;
    std::filesystem::create_directories(tmp / "run");
    tvvr::output::write_png(tmp / "run" / tvvr::output::frame_name(0, tvvr::output::format::png), solid(4, 3, 0, 1, 0), {0, 0, 0});
    for (const bool given : {false, true}) {
        std::vector<std::string> args{"view", (tmp / "run").string(), "--serve", "127.0.0.1:0"};
        if (given) args.insert(args.end(), {"--serve-token", "s3cret"});
        std::string url;
        int plain = 0, with = 0;
        const auto err = tmp / (given ? "err_token.txt" : "err.txt");  // not the other run's
        const auto r = run_tvvr(args, err, {}, [&](pid_t pid) {
            url = wait_for_url(err, pid);
            if (const std::uint16_t port = port_of(url)) {
                plain = get(port, "/").status;
                with = get(port, "/?token=s3cret").status;
            }
            ::kill(pid, SIGINT);
        });
        BOOST_TEST(url.ends_with(given ? "/?token=s3cret" : "/"), url);
        BOOST_TEST(plain == (given ? 401 : 200));
        BOOST_TEST(with == 200);
        BOOST_TEST(r.status == 0, r.err);
    }
}

// A whole `tvvr render --serve` with a client that reads everything and one that never reads
// (a 4 kB receive buffer), the reads slowed to about 3 s (16 steps of 256 kB at 1 MB/s, less the
// I/O manager's first free MiB) so both connect while it goes on: the run ends as it would without them (exit 0, every frame written),
// the reading client gets every row, `finished`, and the close code 1001 (going away).
BOOST_AUTO_TEST_CASE(a_run_with_a_reading_and_a_stalled_client_ends_normally_and_closes_both) {
    tvvr::test::temp_dir tmp;
    const auto synth = run_tvvr({"synth", "-o", (tmp / "series").string(), "--steps", "16", "--size", "40"}, tmp / "synth.txt");
    BOOST_REQUIRE(synth.status == 0);
    std::size_t rows = 0;
    bool finished = false;
    int close_code = 0, status = 0;
    std::string url;
    const auto r = run_tvvr(
        {"render", (tmp / "series").string(), "-o", (tmp / "out").string(), "-P", "2", "-L", "2", "--format", "png", "-q",
         "--io-bandwidth", "1", "--serve", "127.0.0.1:0"},
        tmp / "err.txt", {}, [&](pid_t pid) {
            url = wait_for_url(tmp / "err.txt", pid);
            const std::uint16_t port = port_of(url);
            if (port == 0) return;
            ws_client stalled(port, "/ws");
            int rcv = 4096;
            ::setsockopt(stalled.tcp().socket().native_handle(), SOL_SOCKET, SO_RCVBUF, &rcv, sizeof rcv);
            ws_client reader(port, "/ws");
            status = reader.status();
            try {
                for (;;) {
                    const auto m = reader.next();
                    if (m.opcode == 8) {
                        close_code = m.close_code();
                        break;
                    }
                    if (m.opcode != 1) continue;
                    const auto j = nlohmann::json::parse(m.payload);
                    if (j["type"] == "rows") rows = j["from"].get<std::size_t>() + j["rows"].size();
                    if (j["type"] == "finished") finished = true;
                }
            } catch (const std::exception&) {
            }
        });
    BOOST_TEST(status == 101);
    BOOST_TEST(r.status == 0, r.err);
    BOOST_TEST(r.err == "tvvr: live view at " + url + "\n");
    BOOST_TEST(rows == 16u);
    BOOST_TEST(finished);
    BOOST_TEST(close_code == 1001);
    for (int s = 0; s < 16; ++s)
        BOOST_TEST(std::filesystem::exists(tmp / "out" / tvvr::output::frame_name(s, tvvr::output::format::png)), s);
}

BOOST_AUTO_TEST_CASE(bad_serve_options_fail_before_anything_listens_naming_the_option) {
    tvvr::test::temp_dir tmp;
    std::filesystem::create_directories(tmp / "run");
    tvvr::output::write_png(tmp / "run" / tvvr::output::frame_name(0, tvvr::output::format::png), solid(4, 3, 0, 1, 0), {0, 0, 0});
    for (const auto& [args, names] : std::vector<std::pair<std::vector<std::string>, std::string>>{
             {{"--serve", "localhost:8080"}, "--serve"},
             {{"--serve", "127.0.0.1"}, "--serve"},
             {{"--serve", "127.0.0.1:70000"}, "--serve"},
             {{"--serve", "127.0.0.1:0", "--serve-max-connections", "0"}, "--serve-max-connections"},
             {{"--serve", "127.0.0.1:0", "--serve-token", "a&b"}, "--serve-token"}}) {
        std::vector<std::string> full{"view", (tmp / "run").string()};
        full.insert(full.end(), args.begin(), args.end());
        const auto r = run_tvvr(full, tmp / "err.txt");
        BOOST_TEST(r.status == 2, args[1] << ": " << r.err);  // usage errors, found as the line is parsed
        BOOST_TEST(r.err.find(names) != std::string::npos, r.err);
        BOOST_TEST(std::count(r.err.begin(), r.err.end(), '\n') == 1, r.err);
        BOOST_TEST(r.err.find("live view at") == std::string::npos, r.err);
    }
}

// The token goes into the printed URL and is compared as sent: only A-Z a-z 0-9 - . _ ~ (1 to
// 256 of them). Anything else (UTF-8, control characters that would reach the terminal raw, URL
// delimiters, spaces, nothing) is a usage error of one line that does not repeat the token,
// exit 2, before anything listens; for tvvr render as for tvvr view.
BOOST_AUTO_TEST_CASE(a_serve_token_that_a_url_does_not_carry_as_it_is_is_a_usage_error) {
    tvvr::test::temp_dir tmp;
    std::filesystem::create_directories(tmp / "run");
    tvvr::output::write_png(tmp / "run" / tvvr::output::frame_name(0, tvvr::output::format::png), solid(4, 3, 0, 1, 0), {0, 0, 0});
    for (const std::string& token : std::vector<std::string>{"\xc3\xa9t\xc3\xa9", "a\x1b[2Jb", "a\rb", "a\x07", "a b", "a%20b", "a/b", "a+b", "", std::string(300, 'a')}) {
        for (const bool render : {false, true}) {
            const std::vector<std::string> args =
                render ? std::vector<std::string>{"render", (tmp / "missing").string(), "-o", (tmp / "out").string(), "--serve",
                                                  "127.0.0.1:0", "--serve-token", token}
                       : std::vector<std::string>{"view", (tmp / "run").string(), "--serve", "127.0.0.1:0", "--serve-token", token};
            const auto r = run_tvvr(args, tmp / "err.txt");
            const std::string shown = tvvr::one_line(token).substr(0, 20);
            BOOST_TEST(r.status == 2, shown << (render ? " (render)" : " (view)") << ": " << r.err);
            BOOST_TEST(r.err.find("--serve-token") != std::string::npos, r.err);
            BOOST_TEST(std::count(r.err.begin(), r.err.end(), '\n') == 1, r.err);
            BOOST_TEST(r.err.find_first_of("\x1b\r\x07") == std::string::npos, shown);
            BOOST_TEST(r.err.find("live view at") == std::string::npos, r.err);
            BOOST_TEST(!std::filesystem::exists(tmp / "out"));
        }
    }
    // The characters it takes still work.
    std::string url;
    int with = 0;
    const auto r = run_tvvr({"view", (tmp / "run").string(), "--serve", "127.0.0.1:0", "--serve-token", "A-z_0.9~"}, tmp / "ok.txt", {},
                            [&](pid_t pid) {
                                url = wait_for_url(tmp / "ok.txt", pid);
                                if (const std::uint16_t port = port_of(url)) with = get(port, "/api/run?token=A-z_0.9~").status;
                                ::kill(pid, SIGTERM);
                            });
    BOOST_TEST(url.ends_with("/?token=A-z_0.9~"), url);
    BOOST_TEST(with == 200);
    BOOST_TEST(r.status == 0, r.err);
}

// tvvr view over a directory that is not the run's alone: a frame that is a link (to a secret
// outside it) is not listed, one made a link after the start is refused when asked for, and a
// 40 GiB sparse frame gets 500 while the server goes on. Requests naming another Host (DNS
// rebinding) get 421, a WebSocket from a page of another origin 403.
BOOST_AUTO_TEST_CASE(tvvr_view_serves_only_regular_files_of_its_directory_to_its_own_host_and_origin) {
    tvvr::test::temp_dir tmp;
    const auto run = tmp / "run";
    std::filesystem::create_directories(run);
    std::ofstream(tmp / "secret") << "root:x:0:0 secret key";
    auto frame = [&](int f) { return run / tvvr::output::frame_name(f, tvvr::output::format::png); };
    tvvr::output::write_png(frame(0), solid(4, 3, 0, 1, 0), {0, 0, 0});
    std::filesystem::create_symlink(tmp / "secret", frame(1));
    tvvr::output::write_png(frame(2), solid(4, 3, 0, 0, 1), {0, 0, 0});
    { std::ofstream touch(frame(3)); }
    BOOST_REQUIRE(::truncate(frame(3).c_str(), 40ll << 30) == 0);
    std::string url;
    int first = 0, linked = 0, swapped = 0, huge = 0, again = 0, rebound = 0, foreign_ws = 0, own_ws = 0, frames_done = -1;
    std::string bodies;
    const auto r = run_tvvr({"view", run.string()}, tmp / "err.txt", {}, [&](pid_t pid) {
        url = wait_for_url(tmp / "err.txt", pid);
        const std::uint16_t port = port_of(url);
        if (port == 0) return;
        const std::string p = std::to_string(port);
        std::filesystem::remove(frame(2));
        std::filesystem::create_symlink(tmp / "secret", frame(2));
        first = get(port, "/frames/0.png").status;
        const auto l = get(port, "/frames/1.png"), s = get(port, "/frames/2.png"), h = get(port, "/frames/3.png");
        linked = l.status;
        swapped = s.status;
        huge = h.status;
        bodies = l.body + s.body + h.body;
        again = get(port, "/frames/0.png").status;
        const auto run_json = get(port, "/api/run");
        if (run_json.status == 200) frames_done = nlohmann::json::parse(run_json.body)["frames_done"].get<int>();
        rebound = tvvr::test::get_as(port, "/api/run", "Host: evil.example:" + p + "\r\n").status;
        foreign_ws = ws_client(port, "/ws", "Origin: http://127.0.0.1:" + std::to_string(port + 1) + "\r\n").status();
        own_ws = ws_client(port, "/ws", "Origin: http://127.0.0.1:" + p + "\r\n").status();
        ::kill(pid, SIGTERM);
    });
    BOOST_TEST(first == 200);
    BOOST_TEST(frames_done == 3);  // 0, 2 and 3: the link was not listed
    BOOST_TEST(linked == 404);
    BOOST_TEST(swapped == 500);
    BOOST_TEST(huge == 500);
    BOOST_TEST(bodies.find("root:") == std::string::npos, bodies);
    BOOST_TEST(bodies.find("symbolic link") != std::string::npos, bodies);
    BOOST_TEST(bodies.find("more than the 128 MiB") != std::string::npos, bodies);
    BOOST_TEST(again == 200);
    BOOST_TEST(rebound == 421);
    BOOST_TEST(foreign_ws == 403);
    BOOST_TEST(own_ws == 101);
    BOOST_TEST(r.status == 0, r.err);
    BOOST_TEST(r.err == "tvvr: live view at " + url + "\n");  // no warning: the server never stopped
}

// --metrics names a control file: a FIFO (the read would wait for a writer for ever), /dev/zero
// (never ends) or an 8 GiB file is one line at once, exit 1, nothing listening.
BOOST_AUTO_TEST_CASE(tvvr_view_refuses_a_metrics_file_that_is_a_fifo_a_device_or_huge_at_once) {
    tvvr::test::temp_dir tmp;
    std::filesystem::create_directories(tmp / "run");
    tvvr::output::write_png(tmp / "run" / tvvr::output::frame_name(0, tvvr::output::format::png), solid(4, 3, 0, 1, 0), {0, 0, 0});
    BOOST_REQUIRE(::mkfifo((tmp / "fifo.csv").c_str(), 0600) == 0);
    { std::ofstream touch(tmp / "huge.csv"); }
    BOOST_REQUIRE(::truncate((tmp / "huge.csv").c_str(), 8ll << 30) == 0);
    for (const auto& [file, why] : std::vector<std::pair<std::string, std::string>>{
             {(tmp / "fifo.csv").string(), "is not a regular file"},
             {"/dev/zero", "is not a regular file"},
             {(tmp / "huge.csv").string(), "larger than 256 MiB"}}) {
        const auto r = run_tvvr({"view", (tmp / "run").string(), "--metrics", file}, tmp / "err.txt", {}, {}, std::chrono::seconds(20));
        BOOST_TEST(!r.timed_out, file);
        BOOST_TEST(r.status == 1, file << ": " << r.err);
        BOOST_TEST(r.err.starts_with("tvvr: " + file + ": "), r.err);
        BOOST_TEST(r.err.find(why) != std::string::npos, r.err);
        BOOST_TEST(std::count(r.err.begin(), r.err.end(), '\n') == 1, r.err);
    }
}

// Connections beyond twice --serve-max-connections are closed at once, before the run ends, and
// none of them holds the run: websocketpp armed a 10 s open-handshake timer for each (the idle
// timeout) and the run waited for it. The test keeps opening such connections until the last
// frame is written, then holds them all; the run must exit well within the idle timeout after its
// last frame (5 s: with the timer the last would hold it for about 10 s more). This bounds a
// mechanism (a timer of 10 s), not a speed.
BOOST_AUTO_TEST_CASE(connections_over_the_limit_are_closed_at_once_and_never_hold_the_runs_exit) {
    tvvr::test::temp_dir tmp;
    const auto synth = run_tvvr({"synth", "-o", (tmp / "series").string(), "--steps", "16", "--size", "40"}, tmp / "synth.txt");
    BOOST_REQUIRE(synth.status == 0);
    const auto last = tmp / "out" / tvvr::output::frame_name(15, tvvr::output::format::png);
    int closed_at_once = 0, closed_during_run = 0, kept = 0;
    bool exited_in_time = false;
    double after_last_frame_s = -1;
    std::string url;
    auto exited = [](pid_t pid) {
        siginfo_t info{};
        return ::waitid(P_PID, static_cast<id_t>(pid), &info, WEXITED | WNOHANG | WNOWAIT) == 0 && info.si_pid == pid;
    };
    const auto r = run_tvvr(
        {"render", (tmp / "series").string(), "-o", (tmp / "out").string(), "-P", "2", "--format", "png", "-q", "--io-bandwidth",
         "0.6", "--serve", "127.0.0.1:0", "--serve-max-connections", "1"},
        tmp / "err.txt", {}, [&](pid_t pid) {
            url = wait_for_url(tmp / "err.txt", pid);
            const std::uint16_t port = port_of(url);
            if (port == 0) return;
            // One within the limit, one answered 503 once it sends a request, then four beyond
            // twice the limit: each closed by the server, with the run still going.
            std::vector<std::unique_ptr<tvvr::test::tcp_client>> held;
            for (int i = 0; i < 6; ++i) held.push_back(std::make_unique<tvvr::test::tcp_client>(port, 1));
            for (auto& c : held) {
                // Closed: readable at once, and the read finds the end (or a reset). Held open:
                // nothing to read within 1 s (the server sends nothing unasked).
                pollfd p{c->socket().native_handle(), POLLIN, 0};
                char byte;
                if (::poll(&p, 1, 1000) == 1 && ::recv(p.fd, &byte, 1, 0) <= 0) ++closed_at_once;
                else ++kept;
            }
            if (!exited(pid)) closed_during_run = closed_at_once;
            // More of them until the last frame is there, then wait for the exit holding them all.
            while (!std::filesystem::exists(last) && !exited(pid)) {
                held.push_back(std::make_unique<tvvr::test::tcp_client>(port, 1));
                std::this_thread::sleep_for(std::chrono::milliseconds(100));  // pacing the connections, not ordering
            }
            const auto written = std::chrono::steady_clock::now();
            while (!exited(pid) && std::chrono::steady_clock::now() - written < std::chrono::seconds(30))
                std::this_thread::sleep_for(std::chrono::milliseconds(10));
            after_last_frame_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - written).count();
            exited_in_time = exited(pid) && after_last_frame_s < 5.0;
        });
    BOOST_TEST(r.status == 0, r.err);
    BOOST_TEST(r.err == "tvvr: live view at " + url + "\n");
    BOOST_TEST(closed_at_once == 4);
    BOOST_TEST(kept == 2);
    BOOST_TEST(closed_during_run == 4);  // closed while the run went on, not by its end
    BOOST_TEST(exited_in_time, "the run exited " << after_last_frame_s << " s after its last frame");
    BOOST_TEST_MESSAGE("the run exited " << after_last_frame_s << " s after its last frame, " << closed_at_once
                                         << " connections closed at once");
}

// A closed terminal or ssh session sends SIGHUP: tvvr view stops serving as on SIGTERM (exit 0,
// nothing but its URL line), as a render does (tests/app/test_signals.cpp).
BOOST_AUTO_TEST_CASE(tvvr_view_stops_on_sighup_as_on_sigterm) {
    tvvr::test::temp_dir tmp;
    const auto run = tmp / "run";
    std::filesystem::create_directories(run);
    tvvr::output::write_png(run / tvvr::output::frame_name(0, tvvr::output::format::png), solid(4, 3, 0, 1, 0), {0, 0, 0});
    std::string url;
    int before = 0;
    const auto r = run_tvvr({"view", run.string()}, tmp / "err.txt", {}, [&](pid_t pid) {
        url = wait_for_url(tmp / "err.txt", pid);
        const std::uint16_t port = port_of(url);
        if (port == 0) return;
        before = get(port, "/frames/0.png").status;
        ::kill(pid, SIGHUP);
    });
    BOOST_TEST(before == 200);
    BOOST_TEST(r.status == 0, r.err);
    BOOST_TEST(r.err == "tvvr: live view at " + url + "\n");
}

// With --frames the live view keys frames by their number on the timeline (their files'), not by
// the step they show: 2 steps as 6 frames give 6 frames done, and /frames/5.png is frame_0005.png.
BOOST_AUTO_TEST_CASE(the_live_view_keys_frames_by_their_number_on_the_timeline_not_their_step) {
    tvvr::test::temp_dir tmp;
    const auto synth = run_tvvr({"synth", "-o", (tmp / "series").string(), "--steps", "2", "--size", "24"}, tmp / "synth.txt");
    BOOST_REQUIRE(synth.status == 0);
    std::string url, last_body;
    int frames_done = -1, last = 0;
    const auto out = tmp / "out";
    const auto r = run_tvvr({"render", (tmp / "series").string(), "-o", out.string(), "--frames", "6", "--image", "32x24", "-q",
                             "--serve", "127.0.0.1:0", "--serve-linger"},
                            tmp / "err.txt", {}, [&](pid_t pid) {
                                url = wait_for_url(tmp / "err.txt", pid);
                                const std::uint16_t port = port_of(url);
                                for (int i = 0; port != 0 && i < 2000; ++i) {  // until the run is finished (20 s)
                                    const auto run_json = get(port, "/api/run");
                                    if (run_json.status == 200 && nlohmann::json::parse(run_json.body)["finished"].get<bool>()) {
                                        frames_done = nlohmann::json::parse(run_json.body)["frames_done"].get<int>();
                                        const auto f = get(port, "/frames/5.png");
                                        last = f.status;
                                        last_body = f.body;
                                        break;
                                    }
                                    std::this_thread::sleep_for(std::chrono::milliseconds(10));  // polling the run's state
                                }
                                ::kill(pid, SIGINT);
                            });
    BOOST_TEST(r.status == 0, r.err);
    BOOST_TEST(frames_done == 6);
    BOOST_TEST(last == 200);
    BOOST_TEST((!last_body.empty() && last_body == tvvr::test::read_all(out / tvvr::output::frame_name(5, tvvr::output::format::png))));
}
