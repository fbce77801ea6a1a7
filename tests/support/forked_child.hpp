// Runs a piece of a test in a child process of its own, for what ends a process or may hang it:
// the last net (die_of_memory exits), a wait for ever. The child's stderr is kept; a child still
// running at the deadline is killed and reported as hung, so a hang fails the one check instead
// of the whole suite's timeout.
#pragma once

#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <functional>
#include <string>
#include <thread>

namespace tvvr::test {

struct forked_result {
    bool hung = false;
    int status = -1;  // the exit status; -1 when a signal ended it
    int signal = 0;   // the signal that ended it, if any
    std::string err;  // what it wrote on stderr
};

// Forks; the child runs `body` with stderr to a file and exits with what it returns (it never
// returns into the test). The parent waits at most `deadline`.
inline forked_result in_forked_child(const std::function<int()>& body, std::chrono::seconds deadline) {
    forked_result r;
    char path[] = "/tmp/tvvr-child-XXXXXX";
    const int fd = ::mkstemp(path);
    if (fd < 0) return r;
    const pid_t pid = ::fork();
    if (pid < 0) {
        ::close(fd);
        ::unlink(path);
        return r;
    }
    if (pid == 0) {
        ::dup2(fd, STDERR_FILENO);
        ::_exit(body());
    }
    ::close(fd);
    int status = 0;
    pid_t w = 0;
    const auto until = std::chrono::steady_clock::now() + deadline;
    while ((w = ::waitpid(pid, &status, WNOHANG)) == 0 && std::chrono::steady_clock::now() < until)
        std::this_thread::sleep_for(std::chrono::milliseconds(1));  // polling a child, not ordering threads
    if (w == 0) {
        r.hung = true;
        ::kill(pid, SIGKILL);
        ::waitpid(pid, &status, 0);
    }
    if (WIFEXITED(status)) r.status = WEXITSTATUS(status);
    if (WIFSIGNALED(status)) r.signal = WTERMSIG(status);
    if (FILE* in = std::fopen(path, "r")) {
        char buf[512];
        while (std::fgets(buf, sizeof buf, in)) r.err += buf;
        std::fclose(in);
    }
    ::unlink(path);
    return r;
}

}  // namespace tvvr::test
