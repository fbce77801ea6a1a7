// Helpers of the app suite's hardening and memory cases (test_hardening.cpp, test_memory.cpp).
#pragma once

#include <boost/test/unit_test.hpp>

#include <algorithm>
#include <cstddef>
#include <filesystem>
#include <map>
#include <string>
#include <vector>

#include "support/files.hpp"
#include "support/spawn.hpp"
#include "support/temp_dir.hpp"

namespace tvvr::test::app {
namespace fs = std::filesystem;
using tvvr::test::snapshot;
using tvvr::test::temp_dir;
using tvvr::testing::run_tvvr;

inline std::size_t lines_of(const std::string& s) { return static_cast<std::size_t>(std::count(s.begin(), s.end(), '\n')); }

// What a run that failed or completed left in `out`: no temporary, and every frame byte-equal to
// the run without a limit (`reference`, by name). Returns how many frames are there.
inline std::size_t whole_frames_left(const fs::path& out, const std::map<std::string, std::string>& reference) {
    std::size_t kept = 0;
    if (fs::exists(out))
        for (const auto& [name, bytes] : snapshot(out)) {
            BOOST_TEST_CONTEXT(name) {
                BOOST_TEST(name.find(".tmp") == std::string::npos);
                if (name.rfind("frame_", 0) == 0) {
                    ++kept;
                    BOOST_TEST((reference.count(name) == 1 && reference.at(name) == bytes));
                }
            }
        }
    return kept;
}

// Names in `dir` that start with `prefix` (temporaries left behind).
inline std::vector<std::string> names_with(const fs::path& dir, const std::string& prefix) {
    std::vector<std::string> v;
    for (const auto& e : fs::directory_iterator(dir))
        if (e.path().filename().string().rfind(prefix, 0) == 0) v.push_back(e.path().filename().string());
    return v;
}

inline void synth(const temp_dir& d, const std::string& out, const std::string& size, const std::string& type, int steps) {
    const auto r = run_tvvr({"synth", "-o", (d / out).string(), "--size", size, "--type", type, "--steps", std::to_string(steps)},
                            d / "synth.err");
    BOOST_TEST_REQUIRE(r.status == 0, r.err);
}

}  // namespace tvvr::test::app
