// What the browser checks share: their deadline and failure line, finding Chromium and the tvvr
// under test, starting a child in a process group of its own (and a serving tvvr, up to its URL
// line), ending the children however the check returns, and Chromium's DevTools protocol over
// the test's own HTTP and WebSocket clients.
#pragma once

#include <fcntl.h>
#include <signal.h>
#include <sys/prctl.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <functional>
#include <nlohmann/json.hpp>
#include <sstream>
#include <stdexcept>
#include <string>
#include <thread>
#include <vector>

#include "client.hpp"

namespace tvvr::test::devtools {

namespace fs = std::filesystem;

inline std::string find_in_path(const std::vector<std::string>& names) {
    const char* path = std::getenv("PATH");
    std::stringstream ss(path ? path : "/usr/bin:/bin");
    for (std::string dir; std::getline(ss, dir, ':');)
        for (const auto& n : names)
            if (::access((fs::path(dir) / n).c_str(), X_OK) == 0) return (fs::path(dir) / n).string();
    return {};
}

// Starts argv in a process group of its own with stdout and stderr to `log`. The child is
// killed when this process dies (PR_SET_PDEATHSIG), so a test killed by its timeout leaves no
// browser behind.
inline pid_t spawn(const std::vector<std::string>& argv, const fs::path& log) {
    std::vector<char*> args;
    for (const auto& a : argv) args.push_back(const_cast<char*>(a.c_str()));
    args.push_back(nullptr);
    const pid_t parent = ::getpid();
    const pid_t pid = ::fork();
    if (pid != 0) return pid;
    ::setpgid(0, 0);
    ::prctl(PR_SET_PDEATHSIG, SIGKILL);
    if (::getppid() != parent) ::_exit(127);
    const int fd = ::open(log.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    if (fd >= 0) {
        ::dup2(fd, 1);
        ::dup2(fd, 2);
        ::close(fd);
    }
    // Nothing else this process holds reaches the child: a Chromium that outlives the test (its
    // crash handlers leave the process group) and inherited the descriptor of `flock -s
    // /tmp/tvvr-cpu.lock ...` holds that shared lock for as long as it lives, and no one can take
    // the exclusive lock for a timing.
    ::close_range(3, ~0U, 0);
    ::execvp(args[0], args.data());
    ::_exit(127);
}

inline std::string slurp(const fs::path& p) {
    std::ifstream in(p);
    std::stringstream ss;
    ss << in.rdbuf();
    return ss.str();
}

// A check's deadline (the whole check ends by then, whatever the browser does; meson's timeout
// is 90 s) and its one failure line, "NAME: FAIL: why" on stderr.
struct check {
    const char* name;
    std::chrono::steady_clock::time_point deadline = std::chrono::steady_clock::now() + std::chrono::seconds(75);
    bool late() const { return std::chrono::steady_clock::now() > deadline; }
    int fail(const std::string& why) const {
        std::fprintf(stderr, "%s: FAIL: %s\n", name, why.c_str());
        return 1;
    }
};

// Chromium on PATH, or "" (the check then prints SKIP and exits 77, which meson counts as skipped).
inline std::string find_chromium() { return find_in_path({"chromium", "chromium-browser", "google-chrome"}); }

// The tvvr under test: TVVR_BUILD_DIR's (meson sets it), else ./tvvr.
inline std::string tvvr_binary() {
    const char* build = std::getenv("TVVR_BUILD_DIR");
    return (fs::path(build ? build : ".") / "tvvr").string();
}

// Runs argv to its end, its output in `log`: "" when it exited 0, else why.
inline std::string run_to_end(const std::vector<std::string>& argv, const fs::path& log) {
    const pid_t pid = spawn(argv, log);
    int status = 0;
    if (pid < 0 || waitpid(pid, &status, 0) != pid || !WIFEXITED(status) || WEXITSTATUS(status) != 0)
        return argv[0] + " " + argv[1] + ": " + slurp(log);
    return {};
}

// The children of a check, ended however it returns: the browser's process group and the
// serving tvvr (unless the check reaped it itself).
struct children {
    pid_t browser = -1;
    pid_t server = -1;
    bool server_reaped = false;
    children() = default;
    children(const children&) = delete;
    children& operator=(const children&) = delete;
    void close_browser() {
        if (browser <= 0) return;
        ::kill(-browser, SIGTERM);
        waitpid(browser, nullptr, 0);
        browser = -1;
    }
    ~children() {
        close_browser();
        if (server > 0 && !server_reaped) {
            ::kill(server, SIGTERM);
            waitpid(server, nullptr, 0);
        }
    }
};

// Starts a serving tvvr (argv, its output in `log`) as `kids.server` and waits for its line
// `tvvr: live view at URL`: the URL, or "" with `why` (it ended first, or the deadline passed).
inline std::string start_serving(const std::vector<std::string>& argv, const fs::path& log, const check& c, children& kids,
                                 std::string& why) {
    kids.server = spawn(argv, log);
    if (kids.server < 0) {
        why = "cannot start " + argv[0] + " " + argv[1];
        return {};
    }
    while (!c.late()) {
        const std::string text = slurp(log);
        if (const auto p = text.find("tvvr: live view at "); p != std::string::npos && text.find('\n', p) != std::string::npos)
            return text.substr(p + 19, text.find('\n', p) - p - 19);
        int status = 0;
        if (waitpid(kids.server, &status, WNOHANG) == kids.server) {
            kids.server_reaped = true;
            why = "tvvr " + argv[1] + " ended without serving: " + text;
            return {};
        }
        std::this_thread::sleep_for(std::chrono::milliseconds(20));  // polling a child's output
    }
    why = "no URL line from tvvr " + argv[1] + ": " + slurp(log);
    return {};
}

// Chromium's DevTools HTTP server keeps the connection open whatever the request says, so the
// answer is read by its Content-Length.
inline tvvr::test::http_response devtools_get(std::uint16_t port, const std::string& target) {
    tvvr::test::tcp_client c(port, 5);
    c.send("GET " + target + " HTTP/1.1\r\nHost: 127.0.0.1\r\n\r\n");
    tvvr::test::http_response r = tvvr::test::parse_response(c.read_head());
    std::string length = r.header("Content-Length");
    if (length.empty()) {
        const auto p = r.head.find("Content-Length:");
        if (p != std::string::npos) length = r.head.substr(p + 15, r.head.find("\r\n", p) - p - 15);
    }
    r.body = c.read_exactly(length.empty() ? 0 : std::stoul(length));
    return r;
}

// One DevTools command over the page's WebSocket; its result object.
inline nlohmann::json command(tvvr::test::ws_client& ws, int id, const std::string& method, const nlohmann::json& params) {
    ws.send_text(nlohmann::json{{"id", id}, {"method", method}, {"params", params}}.dump());
    for (;;) {
        const auto m = ws.next();
        if (m.opcode == 8) throw std::runtime_error("DevTools closed the connection");
        const auto j = nlohmann::json::parse(m.payload);
        if (j.value("id", -1) != id) continue;  // events
        if (j.contains("error")) throw std::runtime_error(method + ": " + j["error"].dump());
        return j["result"];
    }
}

// Runtime.evaluate of an expression that returns a JSON string; that JSON parsed.
inline nlohmann::json evaluate(tvvr::test::ws_client& ws, int id, const std::string& expression) {
    const auto r = command(ws, id, "Runtime.evaluate", {{"expression", expression}, {"returnByValue", true}})["result"];
    return r.contains("value") && r["value"].is_string() ? nlohmann::json::parse(r["value"].get<std::string>()) : nlohmann::json();
}

// Page.navigate to `url`, then the JSON of `expression` once it is not null (the page has loaded
// and done what it does); null after `within`, or once the check's `late()` says its time is up.
inline nlohmann::json visit(tvvr::test::ws_client& ws, int& id, const std::string& url, const std::string& expression,
                            std::chrono::seconds within, const std::function<bool()>& late) {
    command(ws, ++id, "Page.navigate", {{"url", url}});
    const auto until = std::chrono::steady_clock::now() + within;
    while (std::chrono::steady_clock::now() < until && !late()) {
        try {
            const auto v = evaluate(ws, ++id, expression);
            if (!v.is_null()) return v;
        } catch (const std::runtime_error&) {
            // the page is being replaced: evaluated in the next one
        }
        std::this_thread::sleep_for(std::chrono::milliseconds(100));
    }
    return nullptr;
}

// Headless Chromium started at `url` (its profile and caches under `dir`, its output in
// dir/chromium.log) and its page of that URL's origin found: the process (a group of its own:
// kill(-pid, ...) ends it), the DevTools port and the page's WebSocket path. On failure pid is
// still set when it started, and `why` says what is missing.
struct browser {
    pid_t pid = -1;
    std::uint16_t devtools_port = 0;
    std::string page_path;  // "/devtools/page/..."
    std::string why;
};
inline browser start_chromium(const std::string& chromium, const std::string& url, const fs::path& dir,
                              std::chrono::steady_clock::time_point until, const std::vector<std::string>& extra = {}) {
    using namespace std::chrono_literals;
    browser b;
    std::vector<std::string> argv{chromium, "--headless=new", "--no-sandbox", "--disable-gpu", "--disable-dev-shm-usage",
                                  "--no-first-run", "--no-default-browser-check", "--disable-extensions",
                                  "--disable-background-networking", "--user-data-dir=" + (dir / "profile").string(),
                                  "--remote-debugging-port=0", "--window-size=1300,900"};
    argv.insert(argv.end(), extra.begin(), extra.end());
    argv.push_back(url);
    b.pid = spawn(argv, dir / "chromium.log");
    if (b.pid < 0) {
        b.why = "cannot start " + chromium;
        return b;
    }
    int port = 0;
    while (port == 0 && std::chrono::steady_clock::now() < until) {
        std::ifstream in(dir / "profile" / "DevToolsActivePort");
        if (!(in >> port)) {
            port = 0;
            std::this_thread::sleep_for(50ms);  // polling Chromium's start
        }
    }
    if (port == 0) {
        b.why = "Chromium opened no DevTools port: " + slurp(dir / "chromium.log");
        return b;
    }
    b.devtools_port = static_cast<std::uint16_t>(port);
    const std::string origin = url.substr(0, url.find('/', 8));
    while (b.page_path.empty() && std::chrono::steady_clock::now() < until) {
        try {
            const auto list = devtools_get(b.devtools_port, "/json/list");
            if (list.status == 200)
                for (const auto& t : nlohmann::json::parse(list.body))
                    if (t.value("type", "") == "page" && t.value("url", "").starts_with(origin))
                        b.page_path = t["webSocketDebuggerUrl"].get<std::string>();
        } catch (const std::exception&) {  // NOLINT(bugprone-empty-catch): not listening yet
        }
        if (b.page_path.empty()) std::this_thread::sleep_for(100ms);
    }
    if (b.page_path.empty()) {
        b.why = "no page of " + origin + " in Chromium's /json/list";
        return b;
    }
    b.page_path = b.page_path.substr(b.page_path.find('/', std::string("ws://").size()));
    return b;
}

}  // namespace tvvr::test::devtools
