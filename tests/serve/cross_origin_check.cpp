// Headless Chromium against `tvvr view` and `tvvr explore` (browser_check.cpp does the same for
// `tvvr render --serve`): for each server, its own page's origin opens the WebSocket (the
// control), then a page of a second origin (another loopback port, served by this test) tries
// what another site's page could do in the user's browser: open the WebSocket and send a view
// change, read the API with fetch, and for explore keep a keyframe (a POST that browsers send
// without asking first) and forget them (a DELETE). None may succeed: the WebSocket never opens
// nor gets a message, the fetch is refused, and the keyframes the test kept itself (one, by a
// client that is not a browser) are still one, checked from outside. Last, each server reached
// under another name (evil.example, which Chromium resolves to 127.0.0.1: DNS rebinding) must
// refuse instead of answering.
// Exit 77 (meson: skipped) when no Chromium is installed; the test never passes then.
#include <signal.h>
#include <sys/wait.h>

#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <nlohmann/json.hpp>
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

const auto deadline = clock_type::now() + 75s;  // meson's timeout is 90 s
bool late() { return clock_type::now() > deadline; }

int fail(const std::string& why) {
    std::fprintf(stderr, "cross_origin_check: FAIL: %s\n", why.c_str());
    return 1;
}

// A serving tvvr: its pid and port, once it printed its URL.
struct server {
    pid_t pid = -1;
    std::uint16_t port = 0;
};
server start_server(const std::vector<std::string>& argv, const fs::path& log) {
    server s;
    s.pid = spawn(argv, log);
    int status = 0;
    while (s.pid > 0 && s.port == 0 && !late()) {
        const std::string text = slurp(log);
        if (const auto p = text.find("tvvr: live view at http://127.0.0.1:"); p != std::string::npos && text.find('\n', p) != std::string::npos)
            s.port = static_cast<std::uint16_t>(std::stoi(text.substr(p + 36)));
        else if (waitpid(s.pid, &status, WNOHANG) == s.pid)
            s.pid = -1;
        else
            std::this_thread::sleep_for(20ms);
    }
    return s;
}

// The JSON of `expression` once it is not null, after navigating to `url`; null by `within`.
nlohmann::json visit(tvvr::test::ws_client& ws, int& id, const std::string& url, const std::string& expression,
                     std::chrono::seconds within) {
    return tvvr::test::devtools::visit(ws, id, url, expression, within, late);
}

int keyframes_of(std::uint16_t port) {
    const auto r = tvvr::test::get(port, "/api/explore");
    return r.status == 200 ? nlohmann::json::parse(r.body)["keyframes"].get<int>() : -1;
}

}  // namespace

int main() {
    const std::string chromium = find_in_path({"chromium", "chromium-browser", "google-chrome"});
    if (chromium.empty()) {
        std::printf("cross_origin_check: SKIP: no chromium on PATH (./run.sh installs Debian's chromium)\n");
        return 77;
    }
    std::setvbuf(stdout, nullptr, _IOLBF, 0);
    const char* build = std::getenv("TVVR_BUILD_DIR");
    const std::string tvvr = (fs::path(build ? build : ".") / "tvvr").string();
    tvvr::test::temp_dir tmp;
    ::setenv("XDG_CACHE_HOME", (tmp / "cache").c_str(), 1);
    auto run = [&](const std::vector<std::string>& argv, const std::string& name) {
        const pid_t p = spawn(argv, tmp / (name + ".log"));
        int status = 0;
        return p > 0 && waitpid(p, &status, 0) == p && WIFEXITED(status) && WEXITSTATUS(status) == 0;
    };
    if (!run({tvvr, "synth", "-o", (tmp / "series").string(), "--steps", "4", "--size", "16"}, "synth"))
        return fail("tvvr synth: " + slurp(tmp / "synth.log"));
    if (!run({tvvr, "render", (tmp / "series").string(), "-o", (tmp / "out").string(), "--format", "png", "--image", "32x32", "-q"}, "render"))
        return fail("tvvr render: " + slurp(tmp / "render.log"));
    const server view = start_server({tvvr, "view", (tmp / "out").string(), "--serve", "127.0.0.1:0"}, tmp / "view.log");
    const server explore = start_server({tvvr, "explore", (tmp / "series").string(), "--image", "32x32", "--serve", "127.0.0.1:0"},
                                        tmp / "explore.log");
    auto stop_servers = [&] {
        for (const server* s : {&view, &explore})
            if (s->pid > 0) {
                ::kill(s->pid, SIGTERM);
                waitpid(s->pid, nullptr, 0);
            }
    };
    if (view.port == 0 || explore.port == 0) {
        stop_servers();
        return fail("a server printed no URL: " + slurp(tmp / "view.log") + slurp(tmp / "explore.log"));
    }
    // One keyframe kept by a client that is not a browser (no Origin): the oracle of the POST and
    // DELETE of the other origin's page below.
    const auto kept = tvvr::test::raw_request(explore.port, "POST /api/keyframes HTTP/1.1\r\nHost: 127.0.0.1:" +
                                                                std::to_string(explore.port) + "\r\nConnection: close\r\n\r\n");
    if (kept.status != 200 || keyframes_of(explore.port) != 1) {
        stop_servers();
        return fail("the test's own keyframe was not kept: " + std::to_string(kept.status));
    }

    const std::string view_url = "http://127.0.0.1:" + std::to_string(view.port) + "/";
    const browser b = start_chromium(chromium, view_url, tmp.path(), deadline, {"--host-resolver-rules=MAP evil.example 127.0.0.1"});
    auto finish = [&](int code) {
        if (b.pid > 0) {
            ::kill(-b.pid, SIGTERM);
            waitpid(b.pid, nullptr, 0);
        }
        stop_servers();
        return code;
    };
    if (!b.why.empty()) return finish(fail(b.why));
    try {
        tvvr::test::ws_client ws(b.devtools_port, b.page_path);
        if (ws.status() != 101) return finish(fail("DevTools WebSocket answered " + std::to_string(ws.status())));
        int id = 0;
        struct target {
            std::string name;
            std::uint16_t port;
            std::string api;    // what a page would read
            std::string extra;  // what more it tries
        };
        // A DELETE is not a request a page may send to another origin unasked: the browser asks
        // first (OPTIONS), and the server's refusal stops it. A POST of text is sent as it is.
        const std::string keyframes = "127.0.0.1:" + std::to_string(explore.port) + "/api/keyframes";
        const std::string explore_extra =
            "window.result.post = 'pending'; window.result.del = 'pending';\n"
            "fetch('http://" + keyframes + "', {method: 'POST', mode: 'no-cors', body: '{\"azimuth\": 99}'})"
            ".then(() => { window.result.post = 'sent'; }, () => { window.result.post = 'refused'; });\n"
            "fetch('http://" + keyframes + "', {method: 'DELETE'})"
            ".then(() => { window.result.del = 'sent'; }, () => { window.result.del = 'refused'; });\n";
        const std::vector<target> targets = {{"tvvr view", view.port, "/api/run", ""},
                                             {"tvvr explore", explore.port, "/api/explore", explore_extra}};
        for (const target& t : targets) {
            const std::string live = "127.0.0.1:" + std::to_string(t.port);
            // The control: the server's own page opens the WebSocket in this browser.
            const auto own = visit(ws, id, "http://" + live + "/",
                                   "(() => { if (!window.__own) { window.__own = {opened: false}; const w = new WebSocket('ws://' + "
                                   "location.host + '/ws'); w.onopen = () => { window.__own.opened = true; }; } "
                                   "return window.__own.opened ? JSON.stringify(window.__own) : 'null'; })()",
                                   15s);
            std::printf("cross_origin_check: %s's own page: %s\n", t.name.c_str(), own.dump().c_str());
            if (own.is_null()) return finish(fail(t.name + ": its own page never opened its WebSocket"));
            const tvvr::test::other_origin evil(tvvr::test::cross_site_page(live, t.api, t.extra));
            // Done once the WebSocket closed or got a message (a hijack: the view's rows, explore's
            // frame of the view change sent), and every fetch settled.
            const std::string settled = "(window.result.closed || window.result.messages > 0) && window.result.api !== 'pending'";
            const std::string done = t.extra.empty() ? settled
                                                     : settled + " && window.result.post !== 'pending' && window.result.del !== 'pending'";
            const auto cross = visit(ws, id, "http://127.0.0.1:" + std::to_string(evil.port()) + "/",
                                     "(window.result && " + done + ") ? JSON.stringify(window.result) : 'null'", 15s);
            std::printf("cross_origin_check: %s from http://127.0.0.1:%u: %s\n", t.name.c_str(), evil.port(), cross.dump().c_str());
            if (cross.is_null()) return finish(fail(t.name + ": the second origin's page never finished"));
            if (cross["opened"].get<bool>() || cross["messages"].get<int>() != 0)
                return finish(fail(t.name + ": a page of another origin opened the WebSocket: " + cross.dump()));
            if (cross["api"].get<std::string>() != "refused")
                return finish(fail(t.name + ": a page of another origin read " + t.api + ": " + cross.dump()));
            if (!t.extra.empty()) {
                if (cross["del"].get<std::string>() != "refused")
                    return finish(fail(t.name + ": a page of another origin sent DELETE /api/keyframes: " + cross.dump()));
                const int now = keyframes_of(t.port);
                if (now != 1)
                    return finish(fail(t.name + ": another origin's POST or DELETE changed the keyframes: " + std::to_string(now) +
                                       " kept, not the test's 1"));
            }
            const auto rebound = visit(ws, id, "http://evil.example:" + std::to_string(t.port) + t.api,
                                       "document.readyState === 'complete' && document.body ? "
                                       "JSON.stringify({text: document.body.innerText.slice(0, 300)}) : 'null'",
                                       15s);
            std::printf("cross_origin_check: %s as http://evil.example:%u%s: %s\n", t.name.c_str(), t.port, t.api.c_str(),
                        rebound.dump().c_str());
            if (rebound.is_null()) return finish(fail(t.name + ": the page under another name never loaded"));
            const std::string text = rebound["text"].get<std::string>();
            if (text.find("settings") != std::string::npos || text.find("series") != std::string::npos ||
                text.find("Host") == std::string::npos)
                return finish(fail(t.name + ": under another name (DNS rebinding) it answered: " + text));
        }
    } catch (const std::exception& e) {
        return finish(fail(std::string("DevTools: ") + e.what()));
    }
    // Both still serve and end on SIGTERM as they do.
    if (tvvr::test::get(view.port, "/api/run").status != 200 || keyframes_of(explore.port) != 1)
        return finish(fail("a server stopped answering its own clients"));
    std::printf("cross_origin_check: view and explore refused another origin's WebSocket, fetch, POST and DELETE, and another Host\n");
    return finish(0);
}
