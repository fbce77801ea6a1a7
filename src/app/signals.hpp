// SIGINT and SIGTERM before the pipeline runs (start-up, the range scan, -L auto's calibration).
#pragma once

namespace tvvr::app {

// Until the run's own handler takes over (pipeline::options::catch_signals), SIGINT and SIGTERM
// end the process at once with one line and status 128 + the signal (130, 143), as a stopped
// run does: nothing has been written yet that a clean stop would need to finish.
void exit_on_signal_before_the_run();

}  // namespace tvvr::app
