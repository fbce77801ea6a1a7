// A real browser against a real run: Debian's Chromium, headless, loads the live view while
// `tvvr render --serve` runs slowed by --io-bandwidth, and the page is read through the DevTools
// protocol: the frame image and the frame counter must advance and the timeline canvas must be
// drawn. Exit 77 (meson: skipped) when no Chromium is installed; the test never passes then.
#include <fcntl.h>
#include <signal.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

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
#include "support/temp_dir.hpp"

extern char** environ;
namespace fs = std::filesystem;
using namespace std::chrono_literals;

namespace {

std::string find_in_path(const std::vector<std::string>& names) {
    const char* path = std::getenv("PATH");
    std::stringstream ss(path ? path : "/usr/bin:/bin");
    for (std::string dir; std::getline(ss, dir, ':');)
        for (const auto& n : names)
            if (::access((fs::path(dir) / n).c_str(), X_OK) == 0) return (fs::path(dir) / n).string();
    return {};
}

// Starts argv in a process group of its own with stdout and stderr to `log`.
pid_t spawn(const std::vector<std::string>& argv, const fs::path& log) {
    posix_spawn_file_actions_t fa;
    posix_spawn_file_actions_init(&fa);
    posix_spawn_file_actions_addopen(&fa, 1, log.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    posix_spawn_file_actions_adddup2(&fa, 1, 2);
    posix_spawnattr_t at;
    posix_spawnattr_init(&at);
    posix_spawnattr_setpgroup(&at, 0);
    posix_spawnattr_setflags(&at, POSIX_SPAWN_SETPGROUP);
    std::vector<char*> args;
    for (const auto& a : argv) args.push_back(const_cast<char*>(a.c_str()));
    args.push_back(nullptr);
    pid_t pid = -1;
    if (posix_spawnp(&pid, args[0], &fa, &at, args.data(), environ) != 0) pid = -1;
    posix_spawn_file_actions_destroy(&fa);
    posix_spawnattr_destroy(&at);
    return pid;
}

std::string slurp(const fs::path& p) {
    std::ifstream in(p);
    std::stringstream ss;
    ss << in.rdbuf();
    return ss.str();
}

int fail(const std::string& why) {
    std::fprintf(stderr, "browser_check: FAIL: %s\n", why.c_str());
    return 1;
}

// One Runtime.evaluate over the page's DevTools WebSocket; the value it returned.
nlohmann::json evaluate(tvvr::test::ws_client& ws, int id, const std::string& expression) {
    ws.send_text(nlohmann::json{{"id", id}, {"method", "Runtime.evaluate"},
                                {"params", {{"expression", expression}, {"returnByValue", true}}}}
                     .dump());
    for (;;) {
        const auto m = ws.next();
        if (m.opcode == 8) throw std::runtime_error("DevTools closed the connection");
        const auto j = nlohmann::json::parse(m.payload);
        if (j.value("id", -1) != id) continue;
        const auto& r = j["result"]["result"];
        return r.contains("value") ? nlohmann::json::parse(r["value"].get<std::string>()) : nlohmann::json();
    }
}

const char* probe = R"JS(JSON.stringify((() => {
  const c = document.getElementById('timeline');
  const d = c.getContext('2d').getImageData(0, 0, c.width, c.height).data;
  let painted = 0;
  for (let i = 3; i < d.length; i += 4) if (d[i] > 0) ++painted;
  const img = document.getElementById('frame');
  return { counter: document.getElementById('counter').textContent, step: Number(img.dataset.step),
           width: img.naturalWidth, bars: Number(c.dataset.bars), painted,
           state: document.getElementById('state').textContent };
})()))JS";

}  // namespace

int main() {
    const std::string chromium = find_in_path({"chromium", "chromium-browser", "google-chrome"});
    if (chromium.empty()) {
        std::printf("browser_check: SKIP: no chromium on PATH (./run.sh installs Debian's chromium)\n");
        return 77;
    }
    const char* build = std::getenv("TVVR_BUILD_DIR");
    const std::string tvvr = (fs::path(build ? build : ".") / "tvvr").string();
    tvvr::test::temp_dir tmp;

    const pid_t synth = spawn({tvvr, "synth", "-o", (tmp / "series").string(), "--steps", "16", "--size", "48"}, tmp / "synth.log");
    int status = 0;
    if (synth < 0 || waitpid(synth, &status, 0) != synth || status != 0) return fail("tvvr synth: " + slurp(tmp / "synth.log"));
    std::uintmax_t bytes = 0;
    for (const auto& e : fs::directory_iterator(tmp / "series")) bytes += e.file_size();
    // The 16 steps take about 24 s to read: long enough for Chromium to start and watch.
    const double mbps = static_cast<double>(bytes) / 24.0 / 1e6;
    const pid_t run = spawn({tvvr, "render", (tmp / "series").string(), "-o", (tmp / "out").string(), "-P", "2", "-L", "2",
                             "--readahead", "0", "--format", "png", "--io-bandwidth", std::to_string(mbps), "-q", "--serve",
                             "127.0.0.1:0"},
                            tmp / "render.log");
    if (run < 0) return fail("cannot start tvvr render");
    std::string url;
    for (int i = 0; i < 600 && url.empty(); ++i) {
        const std::string log = slurp(tmp / "render.log");
        if (const auto p = log.find("tvvr: live view at "); p != std::string::npos && log.find('\n', p) != std::string::npos)
            url = log.substr(p + 19, log.find('\n', p) - p - 19);
        else
            std::this_thread::sleep_for(50ms);
    }
    if (url.empty()) return fail("no URL line from tvvr render: " + slurp(tmp / "render.log"));

    const pid_t browser = spawn({chromium, "--headless=new", "--no-sandbox", "--disable-gpu", "--disable-dev-shm-usage",
                                 "--no-first-run", "--no-default-browser-check", "--disable-extensions",
                                 "--user-data-dir=" + (tmp / "profile").string(), "--remote-debugging-port=0",
                                 "--window-size=1300,900", url},
                                tmp / "chromium.log");
    if (browser < 0) return fail("cannot start " + chromium);
    auto finish = [&](int code) {
        ::kill(-browser, SIGTERM);
        waitpid(browser, nullptr, 0);
        ::kill(run, SIGTERM);
        waitpid(run, nullptr, 0);
        return code;
    };

    int devtools_port = 0;
    for (int i = 0; i < 1200 && devtools_port == 0; ++i) {
        std::ifstream in(tmp / "profile" / "DevToolsActivePort");
        if (!(in >> devtools_port)) {
            devtools_port = 0;
            std::this_thread::sleep_for(50ms);
        }
    }
    if (devtools_port == 0) return finish(fail("Chromium opened no DevTools port: " + slurp(tmp / "chromium.log")));

    std::string page_path;
    for (int i = 0; i < 200 && page_path.empty(); ++i) {
        const auto list = tvvr::test::get(static_cast<std::uint16_t>(devtools_port), "/json/list");
        if (list.status == 200)
            for (const auto& t : nlohmann::json::parse(list.body))
                if (t.value("type", "") == "page" && t.value("url", "").starts_with(url.substr(0, url.find('/', 8))))
                    page_path = t["webSocketDebuggerUrl"].get<std::string>();
        if (page_path.empty()) std::this_thread::sleep_for(100ms);
    }
    if (page_path.empty()) return finish(fail("no page target in Chromium's /json/list"));
    page_path = page_path.substr(page_path.find('/', std::string("ws://").size()));

    try {
        tvvr::test::ws_client ws(static_cast<std::uint16_t>(devtools_port), page_path);
        if (ws.status() != 101) return finish(fail("DevTools WebSocket answered " + std::to_string(ws.status())));
        std::set<int> steps_seen;
        int first_done = -1, last_done = -1, most_bars = 0, most_painted = 0;
        bool pushed = false;
        for (int id = 1; id < 400; ++id) {
            const auto v = evaluate(ws, id, probe);
            if (v.is_object()) {
                const int done = std::atoi(v["counter"].get<std::string>().c_str());
                if (first_done < 0 && v["state"].get<std::string>() != "connecting") first_done = done;
                last_done = done;
                if (v["width"].get<int>() == 256 && v["step"].get<int>() >= 0) steps_seen.insert(v["step"].get<int>());
                most_bars = std::max(most_bars, v["bars"].get<int>());
                most_painted = std::max(most_painted, v["painted"].get<int>());
                pushed = pushed || v["state"].get<std::string>() == "live (WebSocket)";
                std::printf("browser_check: %s\n", v.dump().c_str());
                if (steps_seen.size() >= 3 && last_done > first_done && most_bars > 0 && most_painted > 0 && pushed) break;
                if (v["state"].get<std::string>() == "run finished") break;
            }
            std::this_thread::sleep_for(250ms);
        }
        if (steps_seen.size() < 2) return finish(fail("the frame image did not advance (" + std::to_string(steps_seen.size()) + " frames shown)"));
        if (!(last_done > first_done)) return finish(fail("the frame counter did not advance"));
        if (most_bars == 0 || most_painted == 0) return finish(fail("the timeline canvas was not drawn"));
        if (!pushed) return finish(fail("the page never had its WebSocket"));
        std::printf("browser_check: %zu frames shown, counter %d -> %d, %d bars, %d pixels painted\n", steps_seen.size(),
                    first_done, last_done, most_bars, most_painted);
    } catch (const std::exception& e) {
        return finish(fail(std::string("DevTools: ") + e.what()));
    }
    ::kill(-browser, SIGTERM);
    waitpid(browser, nullptr, 0);
    // The run itself finishes normally with the browser gone.
    if (waitpid(run, &status, 0) != run || !WIFEXITED(status) || WEXITSTATUS(status) != 0)
        return fail("tvvr render did not exit 0: " + slurp(tmp / "render.log"));
    return 0;
}
