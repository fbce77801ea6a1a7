// A test executable that runs tvvr (or calls code that reads model::cache_dir()) must not read
// or write the user's real ~/.cache/tvvr/: -L auto would take a calibration measured by another
// run, and a test would leave files in the home directory. Including this header in the
// suite's main.cpp points XDG_CACHE_HOME at a fresh temporary directory for the whole process
// (children inherit it) and removes it at the end.
#pragma once

#include <cstdlib>
#include <memory>

#include <boost/test/unit_test.hpp>

#include "support/temp_dir.hpp"

namespace tvvr::test {

struct private_cache_home {
    std::unique_ptr<temp_dir> dir = std::make_unique<temp_dir>();
    private_cache_home() { ::setenv("XDG_CACHE_HOME", dir->path().c_str(), 1); }
};

}  // namespace tvvr::test

using tvvr_private_cache_home = tvvr::test::private_cache_home;  // the macro takes a plain name
BOOST_TEST_GLOBAL_FIXTURE(tvvr_private_cache_home);
