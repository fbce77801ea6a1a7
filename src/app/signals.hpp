// SIGINT, SIGTERM and SIGHUP (a closed terminal, handled as SIGTERM) outside the pipeline's own handler (which runs from the first step read to
// the last frame): from the start of main, through start-up, the range scan and -L auto's
// calibration, and in tvvr convert and tvvr synth.
#pragma once

namespace tvvr::app {

// SIGINT, SIGTERM and SIGHUP end the process at once with one line and status 128 + the signal
// (130, 143, 129): nothing has been written yet that a clean stop would need to finish. Installed first
// thing in main for every subcommand; `before` names what was stopped in the line ("before the
// first frame"). The dynamic loader's time before main (157 shared libraries here, 0.05-0.1 s)
// is the one window where a signal still ends tvvr by the signal.
void exit_on_signal(const char* before = "");

// While one lives, the first SIGINT, SIGTERM or SIGHUP only sets tvvr::stop_signal
// (common/stop_signal.hpp): the work stops at its next safe point, removing its temporaries, and
// main exits 128 + the signal. A second signal ends the process at once. The handler goes back
// to exit_on_signal when it ends.
class stop_at_safe_points {
public:
    stop_at_safe_points();
    ~stop_at_safe_points();
    stop_at_safe_points(const stop_at_safe_points&) = delete;
    stop_at_safe_points& operator=(const stop_at_safe_points&) = delete;
};

// Render's pre-run phase: exit_on_signal("before the first frame").
inline void exit_on_signal_before_the_run() { exit_on_signal(" before the first frame"); }

}  // namespace tvvr::app
