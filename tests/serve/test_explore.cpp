// tvvr explore through the real build/tvvr: views on demand equal tvvr render's frames, kept views
// become a camera path tvvr render takes and that reproduces them, bad views get 400, foreign
// origins and hosts are refused, and a flood of view changes coalesces.
#include <boost/test/unit_test.hpp>

#include <sys/wait.h>
#include <unistd.h>

#include <array>
#include <atomic>
#include <chrono>
#include <cmath>
#include <fstream>
#include <map>
#include <nlohmann/json.hpp>
#include <regex>
#include <sstream>
#include <thread>
#include <utility>

#include "child_server.hpp"
#include "client.hpp"
#include "server_helpers.hpp"
#include "output/frame.hpp"
#include "support/sanitizers.hpp"
#include "support/spawn.hpp"
#include "support/temp_dir.hpp"

using tvvr::test::get;
using tvvr::test::wait_for_port;
using tvvr::test::raw_request;
using tvvr::test::ws_client;
using tvvr::testing::run_tvvr;

namespace {


// A series of 4 steps of 24^3 f32 (tvvr synth), made once per test in `dir`.
std::filesystem::path make_series(const tvvr::test::temp_dir& tmp) {
    const auto dir = tmp / "series";
    const auto r = run_tvvr({"synth", "-o", dir.string(), "--steps", "4", "--size", "24", "--type", "f32"}, tmp / "synth.txt");
    BOOST_REQUIRE_MESSAGE(r.status == 0, r.err);
    return dir;
}

// The largest difference of one channel between two PNGs, in 1/255; -1 when their sizes differ.
int largest_difference(const std::string& png_a, const std::filesystem::path& file_b, const tvvr::test::temp_dir& tmp) {
    const auto file_a = tmp / "a.png";
    std::ofstream(file_a, std::ios::binary) << png_a;
    const auto a = tvvr::output::read_png(file_a);
    const auto b = tvvr::output::read_png(file_b);
    if (a.width != b.width || a.height != b.height) return -1;
    int most = 0;
    for (std::size_t i = 0; i < a.rgb.size(); ++i) most = std::max(most, std::abs(int(a.rgb[i]) - int(b.rgb[i])));
    return most;
}

// Whether a PNG has pixels that are not the background (black): the view shows the volume.
bool shows_something(const std::string& png, const tvvr::test::temp_dir& tmp) {
    const auto f = tmp / "b.png";
    std::ofstream(f, std::ios::binary) << png;
    const auto p = tvvr::output::read_png(f);
    return std::any_of(p.rgb.begin(), p.rgb.end(), [](unsigned char c) { return c > 8; });
}

tvvr::test::http_response request(std::uint16_t port, const std::string& method, const std::string& target,
                                  const std::string& body = {}, const std::string& headers = {}) {
    return raw_request(port, method + " " + target + " HTTP/1.1\r\n" + tvvr::test::host_header(port) + headers +
                                 "Content-Length: " + std::to_string(body.size()) + "\r\nConnection: close\r\n\r\n" + body);
}

// tvvr render of one step with the same view and the same -P 2 -L 1, its frame_0000.png.
std::filesystem::path render_step(const tvvr::test::temp_dir& tmp, const std::filesystem::path& series, const std::string& name,
                                  std::vector<std::string> view) {
    std::vector<std::string> args{"render", series.string(), "-o", (tmp / name).string(), "-q", "--format", "png",
                                  "--annotate", "none", "-P", "2", "-L", "1"};
    args.insert(args.end(), view.begin(), view.end());
    const auto r = run_tvvr(args, tmp / (name + ".txt"));
    BOOST_REQUIRE_MESSAGE(r.status == 0, r.err);
    return tmp / name / "frame_0000.png";
}

// Sends `sig` to the child when the test's part of its run ends, also by an exception (a failed
// BOOST_REQUIRE, a JSON error): else run_tvvr would wait for a server that never ends.
struct stop_child {
    pid_t pid;
    int sig;
    ~stop_child() { ::kill(pid, sig); }
};

long rss_kib(pid_t pid) {
    std::ifstream in("/proc/" + std::to_string(pid) + "/status");
    for (std::string line; std::getline(in, line);)
        if (line.starts_with("VmRSS:")) return std::stol(line.substr(6));
    return -1;
}


}  // namespace

BOOST_AUTO_TEST_SUITE(explore)

// P = 2 in one group: every view is cut into two bricks and composited by the nodes, as tvvr
// render -P 2 -L 1 does; the frames agree within 1/255 (here they are the same bytes). Parameters
// left out keep the session's values.
BOOST_AUTO_TEST_CASE(a_view_on_demand_equals_tvvr_renders_frame_of_its_step_within_1_in_255) {
    tvvr::test::temp_dir tmp;
    const auto series = make_series(tmp);
    struct asked {
        std::string query;
        std::vector<std::string> render;
    };
    const std::vector<asked> views{
        {"step=2&azimuth=60&elevation=10&width=96&height=64", {"--steps", "2:2", "--azimuth", "60", "--elevation", "10", "--image", "96x64"}},
        // left out: azimuth, elevation, width and height stay
        {"step=1&zoom=1.5&roll=20&tf=Cool+to+Warm",
         {"--steps", "1:1", "--azimuth", "60", "--elevation", "10", "--image", "96x64", "--zoom", "1.5", "--roll", "20", "--tf",
          "Cool to Warm"}},
        {"step=3&range=0.2,0.9&opacity_scale=3&tf=hot&width=80",
         {"--steps", "3:3", "--azimuth", "60", "--elevation", "10", "--image", "80x64", "--zoom", "1.5", "--roll", "20", "--tf",
          "hot", "--range", "0.2,0.9", "--opacity-scale", "3"}},
    };
    std::vector<tvvr::test::http_response> got;
    const auto r = run_tvvr({"explore", series.string(), "-P", "2", "-L", "1", "--serve", "127.0.0.1:0"}, tmp / "err.txt", {},
                            [&](pid_t pid) {
                                const stop_child stop{pid, SIGTERM};
                                if (const std::uint16_t port = wait_for_port(tmp / "err.txt", pid))
                                    for (const auto& v : views) got.push_back(get(port, "/api/view?" + v.query));
                            });
    BOOST_TEST(r.status == 128 + SIGTERM, r.err);
    BOOST_REQUIRE(got.size() == views.size());
    for (std::size_t i = 0; i < views.size(); ++i) {
        BOOST_TEST_CONTEXT("view " << views[i].query) {
            BOOST_TEST(got[i].status == 200, got[i].body);
            BOOST_TEST(got[i].header("Content-Type") == "image/png");
            BOOST_TEST(shows_something(got[i].body, tmp));
            const auto frame = render_step(tmp, series, "r" + std::to_string(i), views[i].render);
            BOOST_TEST(largest_difference(got[i].body, frame, tmp) <= 1);
        }
    }
    BOOST_TEST(!std::filesystem::exists("frames"));  // explore writes nothing (render's default -o)
}

BOOST_AUTO_TEST_CASE(bad_view_parameters_get_400_with_one_line_naming_the_parameter_and_the_server_serves_on) {
    tvvr::test::temp_dir tmp;
    const auto series = make_series(tmp);
    const std::vector<std::pair<std::string, std::string>> bad{
        {"step=4", "step 4"},
        {"step=-1", "step -1"},
        {"step=1.5", "step=1.5"},
        {"step=", "step="},
        {"azimuth=nan", "azimuth=nan"},
        {"azimuth=inf", "azimuth=inf"},
        {"zoom=0", "zoom 0"},
        {"zoom=1e999", "zoom="},
        {"width=0", "width and height"},
        {"width=5000", "width and height"},
        {"width=4096&height=4096", "width x height"},
        {"range=2,1", "range 2,1"},
        {"range=1", "range=1"},
        {"opacity_scale=-1", "opacity_scale -1"},
        {"tf=nope", "tf:"},
        {"tf=../../etc/passwd", "tf:"},
        {"tf=%zz", "tf=%zz"},
        {"colour=red", "colour: not a view parameter"},
        {"step=1&step=2", "step: given twice"},
    };
    std::vector<tvvr::test::http_response> got;
    int after = 0;
    const auto r = run_tvvr({"explore", series.string(), "-P", "1", "--image", "32x32", "--serve", "127.0.0.1:0"}, tmp / "err.txt",
                            {}, [&](pid_t pid) {
                                const stop_child stop{pid, SIGINT};
                                if (const std::uint16_t port = wait_for_port(tmp / "err.txt", pid)) {
                                    for (const auto& [q, why] : bad) got.push_back(get(port, "/api/view?" + q));
                                    after = get(port, "/api/view?step=1").status;
                                }
                            });
    BOOST_TEST(r.status == 128 + SIGINT, r.err);
    BOOST_REQUIRE(got.size() == bad.size());
    for (std::size_t i = 0; i < bad.size(); ++i) {
        BOOST_TEST_CONTEXT("query " << bad[i].first) {
            BOOST_TEST(got[i].status == 400);
            BOOST_TEST(got[i].body.find(bad[i].second) == 0, got[i].body);
            BOOST_TEST(std::count(got[i].body.begin(), got[i].body.end(), '\n') == 1);
        }
    }
    BOOST_TEST(after == 200);
}

// Views kept at steps 0 and 3 (each a different camera, map and opacity), the path fetched,
// tvvr render --camera-path over every step: its frames 0 and 3 equal the kept views.
BOOST_AUTO_TEST_CASE(kept_views_make_a_camera_path_that_tvvr_render_takes_and_that_reproduces_them_at_their_steps) {
    tvvr::test::temp_dir tmp;
    const auto series = make_series(tmp);
    const std::vector<std::string> keep{"step=0&azimuth=20&elevation=30&zoom=1.2&tf=vorticity&opacity_scale=1",
                                        "step=3&azimuth=110&elevation=-15&roll=10&tf=Viridis+%28matplotlib%29&opacity_scale=2"};
    std::vector<std::string> pngs;
    std::vector<int> posted;
    tvvr::test::http_response path, cleared, path_after, listed, posted_body, explore_info;
    const auto r = run_tvvr(
        {"explore", series.string(), "-P", "2", "--image", "64x48", "--serve", "127.0.0.1:0"}, tmp / "err.txt", {}, [&](pid_t pid) {
                                const stop_child stop{pid, SIGTERM};
            if (const std::uint16_t port = wait_for_port(tmp / "err.txt", pid)) {
                for (const auto& q : keep) {
                    pngs.push_back(get(port, "/api/view?" + q).body);
                    posted.push_back(request(port, "POST", "/api/keyframes").status);  // the current view
                }
                // A keyframe with a body: the view it names, kept without rendering or changing the current one.
                posted_body = request(port, "POST", "/api/keyframes", R"({"step": 2, "azimuth": 5})");
                listed = get(port, "/api/keyframes");
                path = get(port, "/api/camera-path");
                explore_info = get(port, "/api/explore");
                cleared = request(port, "DELETE", "/api/keyframes");
                path_after = get(port, "/api/camera-path");
            }
        });
    BOOST_TEST(r.status == 128 + SIGTERM, r.err);
    BOOST_REQUIRE(pngs.size() == 2);
    BOOST_TEST(posted == (std::vector<int>{200, 200}));
    BOOST_TEST(posted_body.status == 200, posted_body.body);
    BOOST_TEST(nlohmann::json::parse(posted_body.body)["kept"]["elevation"] == -15.0);  // the rest from the current view
    BOOST_TEST(nlohmann::json::parse(listed.body).size() == 3u);
    BOOST_REQUIRE(path.status == 200);
    BOOST_TEST(path.header("Content-Disposition").find("camera_path.json") != std::string::npos);
    const auto info = nlohmann::json::parse(explore_info.body);
    BOOST_TEST(info["keyframes"] == 3);
    BOOST_TEST(info["command"].get<std::string>().find("--camera-path camera_path.json") != std::string::npos);
    BOOST_TEST(cleared.status == 200);
    BOOST_TEST(path_after.status == 404);

    const auto file = tmp / "camera_path.json";
    std::ofstream(file) << path.body;
    const auto out = tmp / "movie";
    const auto rr = run_tvvr({"render", series.string(), "-o", out.string(), "-q", "--format", "png", "--annotate", "none", "-P",
                              "1", "--image", "64x48", "--camera-path", file.string()},
                             tmp / "render.txt");
    BOOST_REQUIRE_MESSAGE(rr.status == 0, rr.err);
    BOOST_TEST(largest_difference(pngs[0], out / "frame_0000.png", tmp) <= 1);
    BOOST_TEST(largest_difference(pngs[1], out / "frame_0003.png", tmp) <= 1);
    // The command line the page offers, as a shell runs it beside camera_path.json (with the
    // frames unannotated, as the views are, in a directory of the test's): the same frames.
    std::string command = info["command"].get<std::string>();
    BOOST_REQUIRE(command.starts_with("tvvr render "));
    command = std::filesystem::absolute(tvvr::testing::tvvr_binary()).string() + command.substr(4) + " -o " + (tmp / "by_command").string() +
              " -q --format png --annotate none";
    const auto sh = tvvr::testing::run_program("/bin/sh", {"-c", "cd " + tmp.path().string() + " && " + command}, tmp / "sh.txt");
    BOOST_REQUIRE_MESSAGE(sh.status == 0, command << ": " << sh.err);
    BOOST_TEST(largest_difference(pngs[0], tmp / "by_command" / "frame_0000.png", tmp) <= 1);
    BOOST_TEST(largest_difference(pngs[1], tmp / "by_command" / "frame_0003.png", tmp) <= 1);
}

BOOST_AUTO_TEST_CASE(a_foreign_origin_or_host_is_refused_on_the_websocket_and_on_every_post_and_delete) {
    tvvr::test::temp_dir tmp;
    const auto series = make_series(tmp);
    const std::string evil = "Origin: http://evil.example\r\n";
    int ws_evil = 0, ws_own = 0, post_evil = 0, delete_evil = 0, post_own = 0, put = 0, host_evil = 0, view_evil = 0, keys = -1;
    const auto r = run_tvvr({"explore", series.string(), "-P", "1", "--image", "32x32", "--serve", "127.0.0.1:0"}, tmp / "err.txt",
                            {}, [&](pid_t pid) {
                                const stop_child stop{pid, SIGTERM};
                                if (const std::uint16_t port = wait_for_port(tmp / "err.txt", pid)) {
                                    const std::string own = "Origin: http://127.0.0.1:" + std::to_string(port) + "\r\n";
                                    ws_evil = ws_client(port, "/ws", evil).status();
                                    ws_own = ws_client(port, "/ws", own).status();
                                    post_evil = request(port, "POST", "/api/keyframes", "", evil).status;
                                    delete_evil = request(port, "DELETE", "/api/keyframes", "", evil).status;
                                    put = request(port, "PUT", "/api/keyframes", "", own).status;
                                    view_evil = get(port, "/api/view?step=1", evil).status;
                                    host_evil = tvvr::test::raw_request(port, "POST /api/keyframes HTTP/1.1\r\nHost: evil.example:" +
                                                                                  std::to_string(port) +
                                                                                  "\r\nContent-Length: 0\r\nConnection: close\r\n\r\n")
                                                    .status;
                                    keys = static_cast<int>(nlohmann::json::parse(get(port, "/api/keyframes").body).size());
                                    post_own = request(port, "POST", "/api/keyframes", "", own).status;
                                }
                            });
    BOOST_TEST(r.status == 128 + SIGTERM, r.err);
    BOOST_TEST(ws_evil == 403);
    BOOST_TEST(ws_own == 101);
    BOOST_TEST(post_evil == 403);
    BOOST_TEST(delete_evil == 403);
    BOOST_TEST(view_evil == 403);
    BOOST_TEST(host_evil == 421);
    BOOST_TEST(put == 405);
    BOOST_TEST(keys == 0);  // none of the refused POSTs kept a view
    BOOST_TEST(post_own == 200);
}

// 1000 view changes sent over the WebSocket as fast as it takes them: far fewer frames come back
// (the host takes only the newest waiting view), the last frame is the last view's, and the
// process's memory after the flood is within 16 MiB of what it was after 50 views.
BOOST_AUTO_TEST_CASE(a_flood_of_1000_view_changes_coalesces_keeps_memory_flat_and_renders_the_last_view) {
    tvvr::test::temp_dir tmp;
    const auto series = make_series(tmp);
    long rss_before = 0, rss_after = 0;
    int frames = 0;
    double last_azimuth = -1;
    std::string last_png, direct;
    const auto r = run_tvvr(
        {"explore", series.string(), "-P", "2", "--image", "64x64", "--serve", "127.0.0.1:0"}, tmp / "err.txt", {}, [&](pid_t pid) {
                                const stop_child stop{pid, SIGTERM};
            const std::uint16_t port = wait_for_port(tmp / "err.txt", pid);
            if (port == 0) return;
            ws_client ws(port, "/ws");
            auto view_of = [](int i) {
                return R"({"type":"view","step":)" + std::to_string(i % 4) + R"(,"azimuth":)" + std::to_string(i) + "}";
            };
            // Warm-up: 50 views one by one, each waited for.
            for (int i = 0; i < 50; ++i) {
                ws.send_text(view_of(i));
                for (;;) {
                    const auto m = ws.next();
                    if (m.opcode == 2) break;
                }
            }
            rss_before = rss_kib(pid);
            for (int i = 1000; i < 2000; ++i) ws.send_text(view_of(i));
            // Frames until the one of the last view.
            for (;;) {
                const auto m = ws.next();
                if (m.opcode == 1) {
                    const auto j = nlohmann::json::parse(m.payload);
                    if (j["type"] == "view") last_azimuth = j["view"]["azimuth"].get<double>();
                    continue;
                }
                if (m.opcode != 2) break;
                ++frames;
                last_png = m.payload;
                if (last_azimuth == 1999) break;
            }
            rss_after = rss_kib(pid);
            direct = get(port, "/api/view?step=3&azimuth=1999").body;  // the same view asked for again
        });
    BOOST_TEST_MESSAGE("flood: " << frames << " frames for 1000 view changes; RSS " << rss_before << " -> " << rss_after << " KiB");
    BOOST_TEST(r.status == 128 + SIGTERM, r.err);
    BOOST_TEST(last_azimuth == 1999);
    BOOST_TEST(frames >= 1);
    BOOST_TEST(frames < 1000);
    BOOST_TEST(last_png == direct);
#ifndef TVVR_UNDER_SHADOW_SANITIZER
    BOOST_TEST(rss_after - rss_before < 16 * 1024, "RSS " << rss_before << " -> " << rss_after << " KiB");
#else
    // ASan's quarantine keeps freed blocks resident (256 MiB by default): RSS is not the program's.
    BOOST_TEST_MESSAGE("RSS bound not checked under ASan/TSan: " << rss_before << " -> " << rss_after << " KiB");
#endif
}

// A drag through the real binary: a view change, then whatever frames are there to read (each
// acknowledged once read, as the page does once it has drawn one), 300 times, then the frames
// until the last view's. For every view change, the frames read after it that show an older view
// (azimuths grow), before the first of it or of a newer one, are at most two: the window of two
// frames in flight. Program order decides "after": no clock is read.
BOOST_AUTO_TEST_CASE(a_dragging_client_that_acknowledges_each_frame_sees_at_most_two_older_frames_after_any_view_change) {
    tvvr::test::temp_dir tmp;
    const auto series = make_series(tmp);
    std::vector<int> events;  // >= 0: a frame of that azimuth read; -1 - i: view change i sent
    const auto r = run_tvvr(
        {"explore", series.string(), "-P", "2", "--image", "96x96", "--serve", "127.0.0.1:0"}, tmp / "err.txt", {}, [&](pid_t pid) {
            const stop_child stop{pid, SIGTERM};
            const std::uint16_t port = wait_for_port(tmp / "err.txt", pid);
            if (port == 0) return;
            ws_client ws(port, "/ws");
            ws.send_text(R"({"type":"got","ticket":0})");  // it acknowledges from the first frame on, as the page says on opening
            int azimuth_of_head = -1;
            std::uint64_t ticket_of_head = 0;
            // Reads one message: a frame's head (remembered), its PNG (then acknowledged), or anything else.
            auto read_one = [&] {
                const auto m = ws.next();
                if (m.opcode == 1) {
                    const auto j = nlohmann::json::parse(m.payload);
                    if (j["type"] == "view") {
                        azimuth_of_head = static_cast<int>(j["view"]["azimuth"].get<double>());
                        ticket_of_head = j["ticket"].get<std::uint64_t>();
                    }
                } else if (m.opcode == 2 && azimuth_of_head >= 0) {
                    events.push_back(azimuth_of_head);
                    ws.send_text(R"({"type":"got","ticket":)" + std::to_string(ticket_of_head) + "}");
                }
            };
            for (int i = 0; i < 300; ++i) {
                ws.send_text(R"({"type":"view","step":1,"azimuth":)" + std::to_string(i) + "}");
                events.push_back(-1 - i);
                while (ws.tcp().readable_within(1)) read_one();
            }
            while (events.back() != 299) read_one();
        });
    BOOST_TEST(r.status == 128 + SIGTERM, r.err);
    int most = 0, frames = 0;
    std::map<int, int> histogram;
    for (std::size_t k = 0; k < events.size(); ++k) {
        if (events[k] >= 0) {
            ++frames;
            continue;
        }
        const int view = -1 - events[k];
        int older = 0;
        bool shown = false;
        for (std::size_t j = k + 1; j < events.size() && !shown; ++j)
            if (events[j] >= 0) {
                if (events[j] >= view) shown = true;
                else ++older;
            }
        if (!shown) continue;
        ++histogram[older];
        most = std::max(most, older);
    }
    std::string h;
    for (const auto& [n, count] : histogram) h += " " + std::to_string(n) + ":" + std::to_string(count);
    BOOST_TEST_MESSAGE("drag of 300 view changes: " << frames << " frames; older frames after a view change, histogram" << h);
    BOOST_TEST(frames >= 1);
    BOOST_TEST(!events.empty());
    BOOST_TEST(events.back() == 299);
    BOOST_TEST(most <= 2);
}

// 1000 GET /api/view from 50 clients at a time, then 1000 from 200 clients at once, each of its own
// view: every answer is the view's PNG or a 503 (replaced by a newer view before it was rendered,
// or past the connection limit), or the connection is closed at once (past twice the limit);
// nothing hangs. Every view rendered was answered (the count tvvr prints at its end equals the
// 200s), fewer were rendered than asked for, the process's memory after the flood is within
// 16 MiB of what it was after the warm-up, and the session's view afterwards is the last one the
// server took, rendered on request.
BOOST_AUTO_TEST_CASE(a_flood_of_1000_view_requests_gets_pngs_or_503s_renders_no_view_nobody_gets_and_keeps_memory_flat) {
    tvvr::test::temp_dir tmp;
    const auto series = make_series(tmp);
    long rss_before = 0, rss_after = 0;
    std::atomic<int> ok{0}, unavailable{0}, closed{0}, other{0};
    int warm = 0;
    bool last_ok = false;
    const auto r = run_tvvr(
        {"explore", series.string(), "-P", "2", "--image", "64x64", "--serve", "127.0.0.1:0"}, tmp / "err.txt", {}, [&](pid_t pid) {
            const stop_child stop{pid, SIGTERM};
            const std::uint16_t port = wait_for_port(tmp / "err.txt", pid);
            if (port == 0) return;
            for (int i = 0; i < 20; ++i) warm += get(port, "/api/view?step=" + std::to_string(i % 4) + "&azimuth=" + std::to_string(i)).status == 200;
            rss_before = rss_kib(pid);
            auto ask = [&](int i) {
                tvvr::test::http_response a;
                try {
                    a = get(port, "/api/view?step=" + std::to_string(i % 4) + "&azimuth=" + std::to_string(i));
                } catch (const std::exception&) {  // reset by a server that closed it at once
                }
                if (a.status == 200 && a.header("Content-Type") == "image/png") ++ok;
                else if (a.status == 503) ++unavailable;
                else if (a.status == 0) ++closed;
                else ++other;
            };
            auto flood = [&](int clients, int each, int first) {
                std::vector<std::thread> t;
                for (int c = 0; c < clients; ++c)
                    t.emplace_back([&, c] {
                        for (int k = 0; k < each; ++k) ask(first + c * each + k);
                    });
                for (auto& x : t) x.join();
            };
            flood(50, 20, 1000);  // 50 at a time
            flood(200, 5, 3000);  // a burst
            rss_after = rss_kib(pid);
            last_ok = get(port, "/api/view").status == 200;  // the session's view: the last one taken
        });
    BOOST_TEST_MESSAGE("GET flood: " << ok << " PNGs, " << unavailable << " 503, " << closed << " closed at once; RSS " << rss_before
                                     << " -> " << rss_after << " KiB");
    BOOST_TEST(r.status == 128 + SIGTERM, r.err);
    BOOST_TEST(warm == 20);
    BOOST_TEST(ok + unavailable + closed == 2000);
    BOOST_TEST(other == 0);
    BOOST_TEST(ok > 0);
    BOOST_TEST(ok < 2000);  // coalesced: not one render per request
    BOOST_TEST(last_ok);
    std::smatch m;
    BOOST_REQUIRE(std::regex_search(r.err, m, std::regex(R"(tvvr: explore: (\d+) views rendered)")));
    BOOST_TEST(std::stoi(m[1]) == warm + ok + 1, r.err);  // each render went to the request that waited for it
#ifndef TVVR_UNDER_SHADOW_SANITIZER
    BOOST_TEST(rss_after - rss_before < 16 * 1024, "RSS " << rss_before << " -> " << rss_after << " KiB");
#else
    // ASan's quarantine keeps freed blocks resident (256 MiB by default): RSS is not the program's.
    BOOST_TEST_MESSAGE("RSS bound not checked under ASan/TSan: " << rss_before << " -> " << rss_after << " KiB");
#endif
}

// Explore's buffers are in the --memory-budget check, and the steps it keeps for visited views
// shrink to fit: a budget under the least it needs is refused with the need (one line, before it
// listens); just above that least, --readahead 1 is lowered to 0: it keeps 2 steps and reads none
// ahead, so visiting steps 0, 1, 2, 0 reads 4 times. With room for K = 1 it keeps 3. It reads
// ahead only while no view waits, so whether the next GET comes first is a race: read ahead
// (step 2 after 0, 1 and step 3 after 2, which pushes step 0 out) it reads 5 times; not, 3 times
// (step 0 is still kept). Never 4, the count of 2 kept steps.
BOOST_AUTO_TEST_CASE(explores_buffers_count_in_the_memory_budget_and_the_kept_steps_shrink_to_fit) {
    tvvr::test::temp_dir tmp;
    const auto dir = tmp / "series";
    const auto made = run_tvvr({"synth", "-o", dir.string(), "--steps", "4", "--size", "64", "--type", "f32"}, tmp / "synth.txt");
    BOOST_REQUIRE_MESSAGE(made.status == 0, made.err);
    const auto refused = run_tvvr({"explore", dir.string(), "-P", "2", "--readahead", "1", "--image", "32x32", "--memory-budget",
                                   "1000000", "--serve", "127.0.0.1:0"},
                                  tmp / "r.txt");
    BOOST_TEST(refused.status == 1);
    BOOST_TEST(refused.err.find("live view at") == std::string::npos);
    std::smatch m;
    BOOST_REQUIRE_MESSAGE(std::regex_search(refused.err, m, std::regex(R"(needs at least, (\d+) bytes)")), refused.err);
    const std::uint64_t least = std::stoull(m[1]);
    auto reads = [&](std::uint64_t budget) {
        const auto r = run_tvvr({"explore", dir.string(), "-P", "2", "--readahead", "1", "--image", "32x32", "--memory-budget",
                                 std::to_string(budget), "--serve", "127.0.0.1:0"},
                                tmp / ("e" + std::to_string(budget) + ".txt"), {}, [&](pid_t pid) {
                                    const stop_child stop{pid, SIGTERM};
                                    const std::uint16_t port = wait_for_port(tmp / ("e" + std::to_string(budget) + ".txt"), pid);
                                    if (port == 0) return;
                                    for (const int step : {0, 1, 2, 0}) BOOST_TEST(get(port, "/api/view?step=" + std::to_string(step)).status == 200);
                                });
        std::smatch n;
        BOOST_REQUIRE_MESSAGE(std::regex_search(r.err, n, std::regex(R"((\d+) steps read, up to (\d+) kept \(--readahead (\d+)\))")),
                              r.err);
        return std::array{std::stoi(n[1]), std::stoi(n[2]), std::stoi(n[3])};
    };
    // One step is 1 MiB: half of one above the least fits K = 0 only.
    const auto tight = reads(least + (512u << 10));
    BOOST_TEST(tight[0] == 4);
    BOOST_TEST(tight[1] == 2);
    BOOST_TEST(tight[2] == 0);
    const auto room = reads(least + (64u << 20));
    BOOST_TEST((room[0] == 5 || room[0] == 3), "steps read: " << room[0]);
    BOOST_TEST(room[1] == 3);
    BOOST_TEST(room[2] == 1);
}

// A step file truncated after explore opened the series: its view fails alone (500, one line
// naming the file; the WebSocket gets an error message), the warning goes to stderr, and every
// other step is still served.
BOOST_AUTO_TEST_CASE(a_step_that_cannot_be_read_fails_its_own_view_and_the_server_serves_the_others) {
    tvvr::test::temp_dir tmp;
    const auto series = make_series(tmp);
    std::vector<std::filesystem::path> files;
    for (const auto& e : std::filesystem::directory_iterator(series)) files.push_back(e.path());
    std::sort(files.begin(), files.end());
    tvvr::test::http_response before, bad, after;
    std::string ws_error;
    const auto r = run_tvvr({"explore", series.string(), "-P", "2", "--readahead", "0", "--image", "32x32", "--serve", "127.0.0.1:0"},
                            tmp / "err.txt", {}, [&](pid_t pid) {
                                const stop_child stop{pid, SIGTERM};
                                const std::uint16_t port = wait_for_port(tmp / "err.txt", pid);
                                if (port == 0) return;
                                before = get(port, "/api/view?step=0");
                                std::filesystem::resize_file(files[2], std::filesystem::file_size(files[2]) / 2);
                                ws_client ws(port, "/ws");
                                bad = get(port, "/api/view?step=2");
                                const auto m = ws.next();
                                if (m.opcode == 1) ws_error = nlohmann::json::parse(m.payload).value("error", "");
                                after = get(port, "/api/view?step=3");
                            });
    BOOST_TEST(r.status == 128 + SIGTERM, r.err);
    BOOST_TEST(before.status == 200);
    BOOST_TEST(bad.status == 500);
    BOOST_TEST(bad.body.find(files[2].filename().string()) != std::string::npos, bad.body);
    BOOST_TEST(std::count(bad.body.begin(), bad.body.end(), '\n') == 1);
    BOOST_TEST(ws_error + "\n" == bad.body);
    BOOST_TEST(r.err.find("tvvr: warning: ") != std::string::npos, r.err);
    BOOST_TEST(after.status == 200);
}

BOOST_AUTO_TEST_CASE(explore_refuses_options_it_cannot_serve_with_a_usage_error_before_it_listens) {
    tvvr::test::temp_dir tmp;
    const auto series = make_series(tmp);
    for (const auto& [option, value] : std::vector<std::pair<std::string, std::string>>{
             {"-L", "auto"}, {"--distribution", "slices"}, {"--steps", "9"}}) {
        const auto r = run_tvvr({"explore", series.string(), "-P", "2", option, value, "--serve", "127.0.0.1:0"}, tmp / "err.txt");
        BOOST_TEST_CONTEXT(option << " " << value) {
            BOOST_TEST((r.status == 2 || r.status == 1), r.err);
            BOOST_TEST(r.err.find("live view at") == std::string::npos);
            BOOST_TEST(r.err.find(option) != std::string::npos, r.err);
            BOOST_TEST(std::count(r.err.begin(), r.err.end(), '\n') == 1, r.err);
        }
    }
}

BOOST_AUTO_TEST_SUITE_END()
