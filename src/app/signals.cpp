// A signal before the run: one line, exit 128 + signal, only async-signal-safe calls.
#include "app/signals.hpp"

#include <signal.h>
#include <unistd.h>

namespace tvvr::app {
namespace {

extern "C" void exit_on_signal(int sig) {
    static const char line[] = "tvvr: stopped by a signal before the first frame\n";
    [[maybe_unused]] const ssize_t n = ::write(STDERR_FILENO, line, sizeof line - 1);
    ::_exit(128 + sig);
}

}  // namespace

void exit_on_signal_before_the_run() {
    struct sigaction sa {};
    sa.sa_handler = exit_on_signal;
    sigemptyset(&sa.sa_mask);
    sigaction(SIGINT, &sa, nullptr);
    sigaction(SIGTERM, &sa, nullptr);
}

}  // namespace tvvr::app
