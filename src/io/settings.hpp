// The I/O part of a run: how its steps are read (the I/O manager's options), how far ahead, and
// what a step that cannot be read does.
#pragma once

#include "io/io_manager.hpp"

namespace tvvr::io {

// What a caller asks of the run's reads (pipeline::options::io); the run plan holds it checked
// (pipeline::run_plan::io). It is the I/O manager's io_options, which the manager takes as they are.
struct settings : io_options {
    int readahead = 1;  // K: steps the host reads ahead of the one it distributes (0: each when needed)
    // --on-error skip: a step that cannot be read or decoded (vanished, truncated, corrupt) is
    // skipped and reported in the result; otherwise it stops the run.
    bool skip_unreadable_steps = false;
};

// Throws tvvr::error naming the option: a negative --readahead, an --io-bandwidth that is not 0
// or a finite rate of at least 1 kB/s.
void check(const settings& s);

}  // namespace tvvr::io
