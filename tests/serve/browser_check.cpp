// A real browser against a real run: Debian's Chromium, headless, loads the live view while
// `tvvr render --serve` runs slowed by --io-bandwidth, and the page is read through the DevTools
// protocol: the frame image must advance (three different steps decoded at the frame's size), the
// frame counter must advance, and the timeline canvas must hold bars of the host's reads and of
// the groups' stages (counted by their colours in the canvas's pixels, not by what the page says
// of itself). Then the same browser visits two pages that are not the live view's own while the
// run still serves: a page of a second origin (another port on loopback, served by this test)
// that opens a WebSocket to the live view, which must be refused (cross-site WebSocket
// hijacking: it must never open nor get a message), and the live view reached under another
// name (evil.example, which Chromium is told resolves to 127.0.0.1: DNS rebinding), which must
// be refused instead of answering the run's settings.
// Exit 77 (meson: skipped) when no Chromium is installed; the test never passes then.
//
//   browser_check [SCREENSHOT.png]   (TVVR_BUILD_DIR: where tvvr is; the screenshot is optional)
#include <fcntl.h>
#include <netinet/in.h>
#include <poll.h>
#include <signal.h>
#include <sys/socket.h>
#include <sys/prctl.h>
#include <sys/wait.h>
#include <unistd.h>

#include <atomic>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <set>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "client.hpp"
#include "devtools.hpp"
#include "other_origin.hpp"
#include "support/temp_dir.hpp"

namespace fs = std::filesystem;
using namespace std::chrono_literals;
using clock_type = std::chrono::steady_clock;

using namespace tvvr::test::devtools;

namespace {

const check c{"browser_check"};
bool late() { return c.late(); }
int fail(const std::string& why) { return c.fail(why); }

// The page's state as the user sees it: the counter's text, the step and size of the decoded
// frame image, and the timeline canvas's pixels in the read and ray-cast colours of app.js.
const char* probe = R"JS(JSON.stringify((() => {
  const c = document.getElementById('timeline');
  const d = c.getContext('2d').getImageData(0, 0, c.width, c.height).data;
  // The stage colours of app.js: read (the host's lane), then the group lanes' stages.
  const colours = [[0x8c, 0x7a, 0xe6], [0xe1, 0xb1, 0x2c], [0x44, 0xbd, 0x32], [0x00, 0x97, 0xe6],
                   [0xe8, 0x41, 0x18], [0xc8, 0xd6, 0xe5]];
  const counts = colours.map(() => 0);
  for (let i = 0; i < d.length; i += 4) {
    if (d[i + 3] === 0) continue;
    for (let k = 0; k < colours.length; ++k)
      if (Math.abs(d[i] - colours[k][0]) + Math.abs(d[i + 1] - colours[k][1]) + Math.abs(d[i + 2] - colours[k][2]) <= 6) ++counts[k];
  }
  const img = document.getElementById('frame');
  return { counter: document.getElementById('counter').textContent, step: Number(img.dataset.step),
           width: img.naturalWidth, height: img.naturalHeight, complete: img.complete,
           read: counts[0], group: counts.slice(1).reduce((a, b) => a + b, 0),
           state: document.getElementById('state').textContent };
})()))JS";

// Page.navigate, then the JSON of `expression` once it is not null (the page has loaded and done
// what it does), or null by the deadline.
nlohmann::json visit(tvvr::test::ws_client& ws, int& id, const std::string& url, const std::string& expression,
                     std::chrono::seconds within) {
    return tvvr::test::devtools::visit(ws, id, url, expression, within, late);
}

}  // namespace

int main(int argc, char** argv) {
    const std::string chromium = find_chromium();
    if (chromium.empty()) {
        std::printf("browser_check: SKIP: no chromium on PATH (./run.sh installs Debian's chromium)\n");
        return 77;
    }
    std::setvbuf(stdout, nullptr, _IOLBF, 0);
    const std::string tvvr = tvvr_binary();
    tvvr::test::temp_dir tmp;
    // tvvr's calibration cache and Chromium's caches go to the test's directory, never ~/.cache.
    ::setenv("XDG_CACHE_HOME", (tmp / "cache").c_str(), 1);

    if (const std::string why = run_to_end({tvvr, "synth", "-o", (tmp / "series").string(), "--steps", "24", "--size", "32"},
                                           tmp / "synth.log");
        !why.empty())
        return fail(why);
    std::uintmax_t bytes = 0;
    for (const auto& e : fs::directory_iterator(tmp / "series")) bytes += e.file_size();
    // The 24 steps take about 20 s to read (less the token bucket's first burst): long enough for Chromium to start and watch frames
    // appear, short enough for the suite.
    const double mbps = static_cast<double>(bytes) / 20.0 / 1e6;
    children kids;
    std::string why;
    const std::string url = start_serving({tvvr, "render", (tmp / "series").string(), "-o", (tmp / "out").string(), "-P", "2", "-L",
                                           "2", "--readahead", "0", "--format", "png", "--image", "160x120", "--io-bandwidth",
                                           std::to_string(mbps), "-q", "--serve", "127.0.0.1:0"},
                                          tmp / "render.log", c, kids, why);
    if (url.empty()) return fail(why);
    const pid_t run = kids.server;
    int status = 0;

    // evil.example is this machine for the browser: the DNS rebinding check below.
    const browser b = start_chromium(chromium, url, tmp.path(), c.deadline, {"--host-resolver-rules=MAP evil.example 127.0.0.1"});
    kids.browser = b.pid;
    if (!b.why.empty()) return fail(b.why);
    const std::string origin = url.substr(0, url.find('/', 8));  // http://127.0.0.1:PORT

    try {
        tvvr::test::ws_client ws(b.devtools_port, b.page_path);
        if (ws.status() != 101) return fail("DevTools WebSocket answered " + std::to_string(ws.status()));
        std::set<int> steps_seen;
        int first_done = -1, last_done = -1, most_read = 0, most_group = 0, id = 0;
        bool pushed = false, finished = false;
        while (!late()) {
            const auto v = evaluate(ws, ++id, probe);
            if (v.is_object()) {
                const int done = std::atoi(v["counter"].get<std::string>().c_str());
                const std::string state = v["state"].get<std::string>();
                if (first_done < 0 && state != "connecting") first_done = done;
                last_done = done;
                if (v["complete"].get<bool>() && v["width"].get<int>() == 160 && v["height"].get<int>() == 120 && v["step"].get<int>() >= 0)
                    steps_seen.insert(v["step"].get<int>());
                most_read = std::max(most_read, v["read"].get<int>());
                most_group = std::max(most_group, v["group"].get<int>());
                pushed = pushed || state == "live (WebSocket)";
                finished = state == "run finished";
                std::printf("browser_check: %s\n", v.dump().c_str());
                if (steps_seen.size() >= 3 && last_done > first_done && most_read > 0 && most_group > 0 && pushed) break;
                if (finished) break;
            }
            std::this_thread::sleep_for(200ms);
        }
        if (argc > 1) {
            const auto shot = command(ws, ++id, "Page.captureScreenshot", {{"format", "png"}});
            std::ofstream(argv[1], std::ios::binary) << tvvr::test::base64_decode(shot["data"].get<std::string>());
        }
        if (steps_seen.size() < 3)
            return fail("the frame image did not advance (" + std::to_string(steps_seen.size()) + " different frames shown)");
        if (!(last_done > first_done)) return fail("the frame counter did not advance");
        if (most_read == 0 || most_group == 0) return fail("the timeline canvas has no read bars or no group-stage bars");
        if (!pushed) return fail("the page never had its WebSocket");
        std::printf("browser_check: %zu frames shown, counter %d -> %d, %d read and %d group-stage pixels in the timeline\n",
                    steps_seen.size(), first_done, last_done, most_read, most_group);

        // Play over the frames done: the shown frame goes round them with "follow" off.
        (void)evaluate(ws, ++id, "document.getElementById('play').click(), 'null'");
        std::set<int> played;
        bool followed = true;
        const auto play_until = clock_type::now() + 8s;
        while (played.size() < 3 && clock_type::now() < play_until && !late()) {
            const auto p = evaluate(ws, ++id, "JSON.stringify({step: Number(document.getElementById('frame').dataset.step), "
                                              "follow: document.getElementById('follow').checked})");
            played.insert(p["step"].get<int>());
            followed = p["follow"].get<bool>();
            std::this_thread::sleep_for(50ms);
        }
        (void)evaluate(ws, ++id, "document.getElementById('play').click(), 'null'");
        if (played.size() < 3 || followed)
            return fail("play did not go round the frames done (" + std::to_string(played.size()) + " shown)");
        std::printf("browser_check: play showed %zu frames of those done\n", played.size());

        // The live view must still be serving (the run goes on) for the refusals to mean anything;
        // the page of its own origin had its WebSocket (above), which is the control.
        const std::uint16_t live_port = static_cast<std::uint16_t>(std::stoi(origin.substr(origin.rfind(':') + 1)));
        auto still_serving = [&] {
            const auto r = tvvr::test::get(live_port, "/api/run");
            return r.status == 200 && !nlohmann::json::parse(r.body)["finished"].get<bool>();
        };
        if (!still_serving()) return fail("the run ended before the cross-site checks; slow its reads further");
        const tvvr::test::other_origin evil(tvvr::test::cross_site_page("127.0.0.1:" + std::to_string(live_port), "/api/run"));
        const auto cross = visit(ws, id, "http://127.0.0.1:" + std::to_string(evil.port()) + "/",
                                 "(window.result && window.result.closed && window.result.api !== 'pending') ? "
                                 "JSON.stringify(window.result) : 'null'",
                                 15s);
        std::printf("browser_check: a page of http://127.0.0.1:%u: %s\n", evil.port(), cross.dump().c_str());
        if (cross.is_null()) return fail("the second origin's page never finished its WebSocket attempt");
        if (cross["opened"].get<bool>() || cross["messages"].get<int>() != 0)
            return fail("a page of another origin opened the live view's WebSocket: " + cross.dump());
        if (cross["api"].get<std::string>() != "refused")
            return fail("a page of another origin read /api/run: " + cross.dump());
        const auto rebound = visit(ws, id, "http://evil.example:" + std::to_string(live_port) + "/api/run",
                                   "document.readyState === 'complete' && document.body ? "
                                   "JSON.stringify({text: document.body.innerText.slice(0, 300)}) : 'null'",
                                   15s);
        std::printf("browser_check: http://evil.example:%u/api/run: %s\n", live_port, rebound.dump().c_str());
        if (rebound.is_null()) return fail("the page under another name never loaded");
        const std::string text = rebound["text"].get<std::string>();
        if (text.find("settings") != std::string::npos || text.find("Host") == std::string::npos)
            return fail("the live view under another name (DNS rebinding) answered: " + text);
        if (!still_serving()) return fail("the run ended during the cross-site checks; slow its reads further");
        std::printf("browser_check: another origin's WebSocket closed with %d without opening, its fetch refused; another Host refused\n",
                    cross["code"].get<int>());
    } catch (const std::exception& e) {
        return fail(std::string("DevTools: ") + e.what());
    }
    kids.close_browser();
    // The run itself finishes normally with the browser gone.
    while (!late() && waitpid(run, &status, WNOHANG) == 0) std::this_thread::sleep_for(50ms);
    if (late()) return fail("tvvr render did not end in time");
    kids.server_reaped = true;
    if (!WIFEXITED(status) || WEXITSTATUS(status) != 0) return fail("tvvr render did not exit 0: " + slurp(tmp / "render.log"));
    return 0;
}
