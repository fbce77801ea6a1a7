// Memory running out in a real run (issue 15), through the real binaries: under ulimit -v, and
// with allocations made to fail (tests/support/fail_malloc.cpp, preloaded) in render and convert.
#include <boost/test/unit_test.hpp>

#include <sys/resource.h>

#include <chrono>
#include <cstdint>
#include <cstdlib>
#include <filesystem>
#include <functional>
#include <map>
#include <string>
#include <utility>
#include <vector>

#include "support/files.hpp"
#include "support/sanitizers.hpp"
#include "support/spawn.hpp"
#include "support/temp_dir.hpp"
#include "app_helpers.hpp"

namespace fs = std::filesystem;
using tvvr::test::read_all;
using tvvr::test::snapshot;
using tvvr::test::temp_dir;
using tvvr::testing::run_tvvr;
using namespace tvvr::test::app;

namespace {

boost::test_tools::assertion_result address_space_can_be_limited(boost::unit_test::test_unit_id) {
    return tvvr::test::not_under_shadow_sanitizer(
        "under ASan or TSan ulimit -v cannot work (their shadow memory is reserved at start): the memory-capped case is skipped");
}

// The address-space limit (ulimit -v) of a child, set between fork and exec.
std::function<void()> address_space_limit(std::uint64_t bytes) {
    return [bytes] {
        rlimit lim{bytes, bytes};
        setrlimit(RLIMIT_AS, &lim);
    };
}

// tests/support/fail_malloc.cpp preloaded into a child: its allocations from..from + count - 1
// fail; with `report`, their count is written there at exit.
struct failing_allocations {
    fs::path library;
    failing_allocations() {
        const char* build = std::getenv("TVVR_BUILD_DIR");
        library = fs::path(build ? build : "build") / "tests/app/libfail_malloc.so";
        BOOST_TEST_REQUIRE(fs::exists(library), library);
    }
    std::function<void()> operator()(long from, long count, const fs::path& report = {}) const {
        return [lib = library, from, count, report] {
            setenv("LD_PRELOAD", lib.c_str(), 1);
            setenv("TVVR_FAIL_MALLOC_FROM", std::to_string(from).c_str(), 1);
            setenv("TVVR_FAIL_MALLOC_COUNT", std::to_string(count).c_str(), 1);
            if (!report.empty()) setenv("TVVR_FAIL_MALLOC_REPORT", report.c_str(), 1);
        };
    }
    // The allocations of `args` run whole, and of its command line's setup (the same command
    // with --help: CLI11 makes some 7000): the failures are placed after the setup, in the run.
    std::pair<long, long> setup_and_total(const temp_dir& d, std::vector<std::string> args) const {
        const auto ref = run_tvvr(args, d / "err", (*this)(-1, 0, d / "calls"));
        BOOST_TEST_REQUIRE(ref.status == 0, ref.err);
        args.push_back("--help");
        BOOST_TEST_REQUIRE(run_tvvr(args, d / "err", (*this)(-1, 0, d / "setup")).status == 0);
        return {std::stol(read_all(d / "setup")), std::stol(read_all(d / "calls"))};
    }
};

}  // namespace

BOOST_AUTO_TEST_SUITE(memory)

// Memory running out anywhere in a run, not only where the up-front check looks: ulimit -v from
// just below what the check refuses to well past what the run needs. Every limit ends in one of
// two ways: exit 0 with every frame, or exit 1 with one line naming the memory. Never a signal
// (SIGSEGV, std::terminate's SIGABRT), never exit 3, never a hang, no temporary left, and every
// frame that was written is whole (byte for byte the frame of a run without a limit). Between
// the check and the real need a small allocation mid-run (a coroutine frame, an Asio handler, a
// mailbox's wake-up, a thread's affinity list) failed and killed the process.
BOOST_AUTO_TEST_CASE(under_any_ulimit_v_a_run_completes_or_fails_with_one_line_naming_the_memory_never_a_crash,
                     *boost::unit_test::precondition(address_space_can_be_limited)) {
    temp_dir d;
    synth(d, "in", "32", "f32", 3);
    // 1024x1024 images make the run's memory (about 330 MB by the up-front count) large beside
    // what tvvr's libraries map; --step 4 keeps each run short.
    auto args = [&](const fs::path& out) {
        std::vector<std::string> a{"render", (d / "in").string(), "-q", "-P", "4", "--image", "1024x1024", "--step", "4"};
        if (out.empty()) a.push_back("--no-output");
        else a.insert(a.end(), {"-o", out.string()});
        return a;
    };
    const auto ref = run_tvvr(args(d / "ref"), d / "err");
    BOOST_TEST_REQUIRE(ref.status == 0, ref.err);
    const auto reference = snapshot(d / "ref");
    std::vector<std::string> frames;
    for (const auto& [name, bytes] : reference)
        if (name.rfind("frame_", 0) == 0) frames.push_back(name);
    BOOST_TEST_REQUIRE(frames.size() == 3u);

    // The smallest limit the up-front check admits, to a megabyte (a refusal comes before any
    // rendering, so each try is quick): it depends on what this build's libraries map.
    auto refused_up_front = [&](std::uint64_t mb) {
        const auto r = run_tvvr(args({}), d / "err", address_space_limit(mb << 20));
        if (r.status == 127) return true;  // too little to load the libraries: below the check too
        return r.status == 1 && r.err.find("the run needs about") != std::string::npos;
    };
    std::uint64_t lo = 64, hi = 4096;  // refused at lo, admitted at hi
    BOOST_TEST_REQUIRE(refused_up_front(lo));
    BOOST_TEST_REQUIRE(!refused_up_front(hi));
    while (hi - lo > 1) {
        const std::uint64_t mid = (lo + hi) / 2;
        (refused_up_front(mid) ? lo : hi) = mid;
    }
    BOOST_TEST_MESSAGE("the up-front check admits -P 4 --image 1024x1024 from ulimit -v " << hi << " MiB");

    // Two limits it refuses, then 12 from the admitted one to 220 MiB above it (the old window
    // of mid-run failures and crashes ended about 130 MiB above), then one that is plenty. The
    // refused two are 8 and 16 MiB under the admitted one: the check's budget is half the usable
    // memory and counts what is already resident, which varies by a few hundred KiB from run to
    // run, so one MiB under the bisection's limit was admitted once.
    std::vector<std::uint64_t> limits{hi - 16, hi - 8};
    for (std::uint64_t mb = hi; mb <= hi + 220; mb += 20) limits.push_back(mb);
    limits.push_back(hi + 1000);
    int refused = 0, failed = 0, completed = 0;
    for (const std::uint64_t mb : limits) {
        const fs::path out = d / ("o" + std::to_string(mb));
        const auto r = run_tvvr(args(out), d / "err", address_space_limit(mb << 20), {}, std::chrono::seconds(60));
        BOOST_TEST_MESSAGE("ulimit -v " << mb << " MiB: exit " << r.status << ", signal " << r.signal << ": " << r.err);
        BOOST_TEST_CONTEXT("ulimit -v " << mb << " MiB (the check admits " << hi << "): exit " << r.status << ", signal "
                                        << r.signal << ": " << r.err) {
            BOOST_TEST(!r.timed_out);
            BOOST_TEST(r.signal == 0);
            BOOST_TEST((r.status == 0 || r.status == 1));
            if (r.status == 1) {
                BOOST_TEST(lines_of(r.err) == 1u);
                BOOST_TEST(r.err.rfind("tvvr: ", 0) == 0u);
                const bool up_front = r.err.find("the run needs about") != std::string::npos;
                BOOST_TEST((up_front || r.err.find("not enough memory") != std::string::npos));
                if (up_front) {
                    ++refused;
                    BOOST_TEST(r.err.find("bytes of memory (steps ") != std::string::npos);
                    BOOST_TEST(r.err.find("images ") != std::string::npos);
                } else {
                    ++failed;
                }
            }
            if (r.status == 0) {
                ++completed;
                BOOST_TEST(r.err.empty());
            }
            // Under ulimit -v the up-front count is what the run uses (malloc held to one arena:
            // each extra arena reserved 64 MiB that ulimit -v counts): 40 MiB above what the
            // check admits, every run completes. Without that, runs 100 MiB above still failed.
            if (mb >= hi + 40) BOOST_TEST(r.status == 0);
            // Whatever the end, every frame there is whole, and no temporary is left.
            const std::size_t kept = whole_frames_left(out, reference);
            if (r.status == 0) BOOST_TEST(kept == frames.size());
        }
        std::error_code ignore;
        fs::remove_all(out, ignore);
    }
    BOOST_TEST_MESSAGE("refused up front " << refused << ", failed mid-run " << failed << ", completed " << completed);
    BOOST_TEST(refused >= 2);
    BOOST_TEST(completed >= 1);
}


// Allocations made to fail inside a real run (tests/support/fail_malloc.cpp, preloaded): from
// the n-th call on, for a burst of 20 calls, for good, or just the one, at 18 places spread over
// the run's allocations (the plan, the threads' start, frames in flight, the stop). The ulimit -v sweep
// above no longer reaches these paths (the up-front count is now what a run uses); this does,
// wherever the failure lands: exit 0 with every frame, or exit 1 with one line naming the
// memory, never a signal or a hang, no temporary left, every written frame whole. Before the
// last net (common/out_of_memory.hpp) nearly every such run ended in std::terminate's SIGABRT.
// Both formats, so that the PNG frames' annotation is among the places: FreeType out of memory
// in a frame's text left its face broken, and the next frame's text died of SIGSEGV inside
// FreeType (session 10; the glyphs are now rendered once, when the font is made). Both formats
// then also showed EXR frames renamed into place with scan lines missing, 2 of the 12 places
// in one run (OpenEXR lost the failure; write_exr now reads its encoding back). The single
// failures came in session 11, after CI hung once on a burst: a run that goes on after one
// failure is where a lost error shows (frames without their text, exit 0, when FreeType lost a
// module; a node waiting for ever when its peer router died); docs/testing.md has the sweeps.
BOOST_AUTO_TEST_CASE(an_allocation_failing_anywhere_in_a_run_ends_it_with_one_line_never_a_crash,
                     *boost::unit_test::precondition(address_space_can_be_limited)) {
    const failing_allocations failing;
    temp_dir d;
    synth(d, "in", "16", "f32", 3);
    auto args = [&](const fs::path& out) {
        return std::vector<std::string>{"render", (d / "in").string(), "-o", out.string(), "-q", "-P", "4", "--image", "128x128",
                                        "--format", "both"};
    };
    // The run without a failure: the reference frames, and the allocations to place failures among.
    const auto [setup, calls] = failing.setup_and_total(d, args(d / "ref"));
    BOOST_TEST_REQUIRE(calls > setup + 100);
    const auto reference = snapshot(d / "ref");
    int failed = 0, completed = 0;
    for (int k = 0; k < 18; ++k) {
        const long from = setup + (calls - setup) * k / 18;
        const long count = k % 3 == 0 ? 20 : k % 3 == 1 ? 1L << 40 : 1;  // a burst, for good, or one
        const fs::path out = d / ("o" + std::to_string(k));
        const auto r = run_tvvr(args(out), d / "err", failing(from, count), {}, std::chrono::seconds(60));
        BOOST_TEST_MESSAGE("allocations " << from << " to " << from + count << " of " << calls << " fail: exit " << r.status
                                          << ", signal " << r.signal << ": " << r.err);
        BOOST_TEST_CONTEXT("allocations from " << from << " of " << calls << " (" << count << " of them) fail: exit "
                                               << r.status << ", signal " << r.signal << ": " << r.err) {
            BOOST_TEST(!r.timed_out);
            BOOST_TEST(r.signal == 0);
            BOOST_TEST((r.status == 0 || r.status == 1));
            if (r.status == 1) {
                ++failed;
                BOOST_TEST(lines_of(r.err) == 1u);
                BOOST_TEST(r.err.rfind("tvvr: ", 0) == 0u);
                BOOST_TEST((r.err.find("not enough memory") != std::string::npos ||
                            r.err.find("Cannot allocate memory") != std::string::npos));
            }
            const std::size_t kept = whole_frames_left(out, reference);
            if (r.status == 0) {
                ++completed;
                BOOST_TEST(kept == 6u);  // 3 steps, EXR and PNG
            }
        }
    }
    BOOST_TEST_MESSAGE("failed " << failed << ", completed " << completed);
    BOOST_TEST(failed >= 6);  // the failures landed in the run, not only where nothing allocates
}

// The annotation font with one allocation failing, at each of its allocations in turn
// (tests/app/font_probe.cpp, a process of its own: FreeType allocates with malloc, which only
// the preloaded fail_malloc makes fail): the text drawn exactly as without the failure, or one
// line naming the memory, never a signal. Session 11 found, with FreeType 2.12: one failure in
// FT_Init_FreeType (a module it could not add, ignored) gave a font that drew no text, exit 0,
// which in a run meant PNG frames without their annotation; and one in the TrueType
// interpreter's context (TT_New_Context, in FT_Load_Glyph) crashed FreeType (SIGSEGV).
BOOST_AUTO_TEST_CASE(an_allocation_failing_while_the_font_is_made_is_one_line_or_the_same_text,
                     *boost::unit_test::precondition(address_space_can_be_limited)) {
    const failing_allocations failing;
    temp_dir d;
    const char* build = std::getenv("TVVR_BUILD_DIR");
    const std::string probe = (fs::path(build ? build : "build") / "tests/app/font_probe").string();
    const auto ref = tvvr::testing::run_program(probe, {}, d / "err", d / "out", failing(-1, 0, d / "calls"));
    BOOST_TEST_REQUIRE(ref.status == 0, ref.err);
    const long calls = std::stol(read_all(d / "calls"));
    BOOST_TEST_REQUIRE(calls > 100);
    int same = 0, failed = 0;
    for (long from = 0; from < calls; ++from) {
        const auto r = tvvr::testing::run_program(probe, {}, d / "err", d / "out", failing(from, 1));
        BOOST_TEST_CONTEXT("allocation " << from << " of " << calls << " fails: exit " << r.status << ", signal "
                                         << r.signal << ", stdout " << r.out << ", stderr " << r.err) {
            BOOST_TEST(r.signal == 0);
            BOOST_TEST((r.status == 0 || r.status == 1));
            if (r.status == 0) {
                ++same;
                BOOST_TEST(r.out == ref.out);  // the same pixels: no glyph left out
            } else {
                ++failed;
                BOOST_TEST(lines_of(r.err) == 1u);
                // FreeType's own allocations end through the last net; the font's are bad_alloc.
                BOOST_TEST((r.err == "tvvr: not enough memory for the annotation font (FreeType)\n" || r.err == "std::bad_alloc\n"));
            }
        }
    }
    BOOST_TEST_MESSAGE("font: " << calls << " allocations; the same text " << same << ", one line " << failed);
    BOOST_TEST(failed > calls / 2);
}

// The same for tvvr convert, over a store it replaces: wherever the failure lands, exit 0 with
// the new store, or exit 1 with one line and the old store as it was (or the new one, when the
// failure came after it was put in place); never a signal, never a mix, and no temporary
// directory left beside it. Before remove_flat_directory, 3 of these 12 runs left one: the
// std::filesystem::remove_all of the failure path allocates, and failing ends in std::terminate.
BOOST_AUTO_TEST_CASE(an_allocation_failing_anywhere_in_a_convert_leaves_the_old_store_or_the_new_and_no_temporary,
                     *boost::unit_test::precondition(address_space_can_be_limited)) {
    const failing_allocations failing;
    temp_dir d;
    synth(d, "old", "12", "u8", 2);
    synth(d, "new", "16", "f32", 4);
    auto args = [&](const fs::path& store) {
        return std::vector<std::string>{"convert", (d / "new").string(), "-o", store.string(), "--bricks", "4"};
    };
    const auto [setup, calls] = failing.setup_and_total(d, args(d / "ref"));
    BOOST_TEST_REQUIRE(calls > setup + 50);
    const auto new_store = snapshot(d / "ref");
    int failed = 0, completed = 0;
    for (int k = 0; k < 12; ++k) {
        const fs::path store = d / ("s" + std::to_string(k));
        BOOST_TEST_REQUIRE(run_tvvr({"convert", (d / "old").string(), "-o", store.string(), "--bricks", "2"}, d / "err").status == 0);
        const auto old_store = snapshot(store);
        const long from = setup + (calls - setup) * k / 12;
        const long count = k % 2 == 0 ? 20 : 1L << 40;  // a burst, or for good
        const auto r = run_tvvr(args(store), d / "err", failing(from, count), {}, std::chrono::seconds(60));
        BOOST_TEST_CONTEXT("allocations from " << from << " of " << calls << " (" << count << " of them) fail: exit "
                                               << r.status << ", signal " << r.signal << ": " << r.err) {
            BOOST_TEST(!r.timed_out);
            BOOST_TEST(r.signal == 0);
            BOOST_TEST((r.status == 0 || r.status == 1));
            const auto now = snapshot(store);
            if (r.status == 0) {
                ++completed;
                BOOST_TEST((now == new_store));
            } else {
                ++failed;
                BOOST_TEST(lines_of(r.err) == 1u);
                BOOST_TEST(r.err.rfind("tvvr: ", 0) == 0u);
                BOOST_TEST((now == old_store || now == new_store));
            }
            BOOST_TEST(names_with(d.path(), ".s" + std::to_string(k) + ".tmp").empty());
        }
    }
    BOOST_TEST_MESSAGE("convert: failed " << failed << ", completed " << completed);
    BOOST_TEST(failed >= 6);
}

BOOST_AUTO_TEST_SUITE_END()
