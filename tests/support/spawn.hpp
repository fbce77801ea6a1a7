// Runs the real tvvr binary as a child process, with a deadline, for tests of what a user sees.
#pragma once

#include <fcntl.h>
#include <signal.h>
#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cstdlib>
#include <filesystem>
#include <functional>
#include <fstream>
#include <sstream>
#include <string>
#include <thread>
#include <utility>
#include <vector>

namespace tvvr::testing {

inline std::filesystem::path tvvr_binary() {
    const char* dir = std::getenv("TVVR_BUILD_DIR");
    return std::filesystem::path(dir ? dir : "build") / "tvvr";
}

struct child_result {
    int status = -1;       // exit status, or -1 when killed by a signal
    int signal = 0;        // the signal that ended it, if any
    bool timed_out = false;
    std::string err;       // what it wrote on stderr
    std::string out;       // what it wrote on stdout, when run_program was given a file for it
};

// Starts `bin` with `args`, stderr to `err_file` (stdout to `out_file`, or /dev/null when empty);
// `before_exec` runs in the child (limits); `while_running` runs in the parent with the child's
// pid until it returns. The child is killed at `deadline`.
inline child_result run_program(const std::string& bin, const std::vector<std::string>& args,
                                const std::filesystem::path& err_file, const std::filesystem::path& out_file = {},
                                std::function<void()> before_exec = {}, std::function<void(pid_t)> while_running = {},
                                std::chrono::seconds deadline = std::chrono::seconds(60)) {
    pid_t pid = fork();
    if (pid == 0) {
        const int fd = open(err_file.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
        dup2(fd, 2);
        const int out = out_file.empty() ? open("/dev/null", O_WRONLY) : open(out_file.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
        dup2(out, 1);
        const int in = open("/dev/null", O_RDONLY);
        dup2(in, 0);
        // The signals the tests send start at their defaults, unblocked, as under a terminal:
        // a suite run under nohup (SIGHUP ignored) or as a shell's background job (SIGINT and
        // SIGQUIT ignored) would pass those on through exec, and tvvr keeps a signal ignored
        // when it starts so (nohup's meaning). A test that wants one ignored says so in before_exec.
        for (const int s : {SIGHUP, SIGINT, SIGQUIT, SIGTERM}) signal(s, SIG_DFL);
        sigset_t none;
        sigemptyset(&none);
        sigprocmask(SIG_SETMASK, &none, nullptr);
        if (before_exec) before_exec();
        std::vector<char*> argv{const_cast<char*>(bin.c_str())};
        for (const auto& a : args) argv.push_back(const_cast<char*>(a.c_str()));
        argv.push_back(nullptr);
        execv(bin.c_str(), argv.data());
        _exit(127);
    }
    child_result r;
    if (while_running) while_running(pid);
    const auto end = std::chrono::steady_clock::now() + deadline;
    int st = 0;
    for (;;) {
        const pid_t w = waitpid(pid, &st, WNOHANG);
        if (w == pid) break;
        if (std::chrono::steady_clock::now() > end) {
            kill(pid, SIGKILL);
            waitpid(pid, &st, 0);
            r.timed_out = true;
            break;
        }
        std::this_thread::sleep_for(std::chrono::milliseconds(10));  // polling a child, not ordering threads
    }
    if (WIFEXITED(st)) r.status = WEXITSTATUS(st);
    if (WIFSIGNALED(st)) r.signal = WTERMSIG(st);
    std::ifstream in(err_file);
    std::stringstream ss;
    ss << in.rdbuf();
    r.err = ss.str();
    if (!out_file.empty()) {
        std::ifstream o(out_file);
        std::stringstream os;
        os << o.rdbuf();
        r.out = os.str();
    }
    return r;
}

// Starts tvvr with `args`; see run_program.
inline child_result run_tvvr(const std::vector<std::string>& args, const std::filesystem::path& err_file,
                             std::function<void()> before_exec = {}, std::function<void(pid_t)> while_running = {},
                             std::chrono::seconds deadline = std::chrono::seconds(60)) {
    return run_program(tvvr_binary().string(), args, err_file, {}, std::move(before_exec), std::move(while_running),
                       deadline);
}

inline int count_lines(const std::filesystem::path& csv) {
    std::ifstream in(csv);
    int n = 0;
    for (std::string line; std::getline(in, line);) n += !line.empty();
    return n;
}

}  // namespace tvvr::testing
