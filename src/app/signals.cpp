// SIGINT, SIGTERM and SIGHUP outside the pipeline: exit at once, or stop at the next safe point. Only
// async-signal-safe calls in the handler.
#include "app/signals.hpp"

#include <signal.h>
#include <unistd.h>

#include <atomic>

#include "common/stop_signal.hpp"

namespace tvvr::app {
namespace {

std::atomic<bool> polling{false};
std::atomic<const char*> exit_note{""};
static_assert(std::atomic<bool>::is_always_lock_free && std::atomic<const char*>::is_always_lock_free);

void append(char*& at, const char* end, const char* s) {
    while (*s != '\0' && at < end) *at++ = *s++;
}

extern "C" void on_signal(int sig) {
    if (polling.load() && stop_signal.load() == 0) {
        stop_signal.store(sig);  // the work unwinds at its next safe point
        return;
    }
    // "tvvr: stopped by signal 2 (SIGINT) before the first frame\n", built without stdio.
    char line[160];
    char* at = line;
    const char* end = line + sizeof line - 1;
    append(at, end, "tvvr: stopped by signal ");
    char digits[4] = {static_cast<char>('0' + sig / 10 % 10), static_cast<char>('0' + sig % 10), '\0', '\0'};
    append(at, end, sig >= 10 ? digits : digits + 1);
    append(at, end, sig == SIGINT ? " (SIGINT)" : sig == SIGTERM ? " (SIGTERM)" : sig == SIGHUP ? " (SIGHUP)" : "");
    append(at, end, exit_note.load());
    *at++ = '\n';
    [[maybe_unused]] const ssize_t n = ::write(STDERR_FILENO, line, static_cast<std::size_t>(at - line));
    ::_exit(128 + sig);
}

void install() {
    struct sigaction sa {};
    sa.sa_handler = on_signal;
    sa.sa_flags = SA_RESTART;  // a read or write in progress goes on; the work polls the flag
    sigemptyset(&sa.sa_mask);
    sigaddset(&sa.sa_mask, SIGINT);  // one handler at a time: a second signal waits for the first
    sigaddset(&sa.sa_mask, SIGTERM);
    sigaddset(&sa.sa_mask, SIGHUP);
    sigaction(SIGINT, &sa, nullptr);
    sigaction(SIGTERM, &sa, nullptr);
    // A closed terminal or ssh session: a stop like SIGTERM's, not the default end by the signal
    // (which left a movie's temporary behind). Under nohup (SIGHUP ignored when tvvr started)
    // it stays ignored, as the user asked.
    struct sigaction hup {};
    if (sigaction(SIGHUP, nullptr, &hup) == 0 && hup.sa_handler != SIG_IGN) sigaction(SIGHUP, &sa, nullptr);
}

}  // namespace

void exit_on_signal(const char* before) {
    exit_note.store(before);
    polling.store(false);
    install();
}

stop_at_safe_points::stop_at_safe_points() {
    polling.store(true);
    install();
}

stop_at_safe_points::~stop_at_safe_points() { exit_on_signal(); }

}  // namespace tvvr::app
