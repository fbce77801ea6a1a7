// The command-line conventions of issue 15 for every subcommand of both binaries, through the
// real binaries: a usage error exits 2 with one line and that subcommand's --help hint (also a
// value tvvr itself refuses), a failed rename names its own errno, and output that cannot be
// written to stdout is an error, not exit 0.
#include <boost/test/unit_test.hpp>

#include <fcntl.h>
#include <unistd.h>

#include <algorithm>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include "support/full_disk.hpp"
#include "support/spawn.hpp"
#include "support/temp_dir.hpp"

namespace fs = std::filesystem;
using tvvr::test::can_mount_tmpfs;
using tvvr::test::full_disk;
using tvvr::test::temp_dir;
using tvvr::testing::child_result;
using tvvr::testing::run_program;
using tvvr::testing::run_tvvr;

namespace {

std::size_t lines_of(const std::string& s) { return static_cast<std::size_t>(std::count(s.begin(), s.end(), '\n')); }

std::string bench_binary() {
    const char* dir = std::getenv("TVVR_BUILD_DIR");
    return std::string(dir ? dir : "build") + "/tvvr-bench";
}

}  // namespace

BOOST_AUTO_TEST_SUITE(conventions)

BOOST_AUTO_TEST_CASE(every_subcommands_usage_error_exits_2_naming_its_own_help) {
    temp_dir d;
    struct usage {
        std::string bin;
        std::vector<std::string> args;
        std::string hint;
    };
    const std::string tvvr = tvvr::testing::tvvr_binary().string(), bench = bench_binary();
    const std::vector<usage> cases = {
        {tvvr, {"convert", "x", "-o", "y", "--bricks", "two"}, "(see tvvr convert --help)"},
        {tvvr, {"info"}, "(see tvvr info --help)"},
        {tvvr, {"model", "simulate", "--bogus"}, "(see tvvr model simulate --help)"},
        {tvvr, {"model", "choose", "-P", "x"}, "(see tvvr model choose --help)"},
        {tvvr, {"model", "calibrate"}, "(see tvvr model calibrate --help)"},
        {tvvr, {"view"}, "(see tvvr view --help)"},
        {tvvr, {"demo", "-P", "x"}, "(see tvvr demo --help)"},
        {tvvr, {"nosuch"}, "(see tvvr --help)"},
        // Values that CLI11 passes and tvvr refuses are usage errors too (they exited 1).
        {tvvr, {"render", "x", "--format", "gif"}, "--format gif: expected one of exr, png, both or none (see tvvr render --help)"},
        {tvvr, {"render", "x", "-L", "x"}, "-L x: expected an integer dividing P, or auto (see tvvr render --help)"},
        {tvvr, {"render", "x", "--image", "axb"}, "(see tvvr render --help)"},
        {tvvr, {"render", "x", "--on-error", "maybe"}, "(see tvvr render --help)"},
        {tvvr, {"model", "predict", "--calibration", "c.csv", "--model", "x"}, "(see tvvr model predict --help)"},
        // tvvr-bench named its top level's help for every subcommand's error.
        {bench, {"runtime", "--bogus"}, "(see tvvr-bench runtime --help)"},
        {bench, {"io"}, "(see tvvr-bench io --help)"},
        {bench, {"render"}, "(see tvvr-bench render --help)"},
        {bench, {"render", "--csv", "c.csv", "--isa", "AVX9"}, "--isa: AVX9 is not an instruction set this CPU runs"},
        {bench, {"render", "--csv", "c.csv", "--kernels", "simd,fast"}, "--kernels: fast not in {scalar,simd,"},
        {bench, {"soak", "--steps", "x"}, "(see tvvr-bench soak --help)"},
        {bench, {"sweep"}, "(see tvvr-bench sweep --help)"},
        {bench, {"plot"}, "(see tvvr-bench plot --help)"},
        {bench, {"paper"}, "(see tvvr-bench paper --help)"},
        {bench, {"regroup"}, "(see tvvr-bench regroup --help)"},
        {bench, {}, "(see tvvr-bench --help)"},
    };
    for (const auto& c : cases) {
        const child_result r = run_program(c.bin, c.args, d / "err");
        BOOST_TEST_CONTEXT(fs::path(c.bin).filename().string() << " " << (c.args.empty() ? "" : c.args[0]) << ": " << r.err) {
            BOOST_TEST(r.status == 2);
            BOOST_TEST(lines_of(r.err) == 1u);
            BOOST_TEST(r.err.find(c.hint) != std::string::npos);
        }
    }
}

BOOST_AUTO_TEST_CASE(the_render_benchmark_restricted_to_one_target_and_two_loops_writes_just_their_rows) {
    // --isa and --kernels (profiling, A/B runs): the kernel table has one row per loop asked for,
    // at the target asked for; the node table follows (one row for --nodes 1).
    temp_dir d;
    const auto r = run_program(bench_binary(), {"render", "--csv", (d / "k.csv").string(), "--size", "16", "--image", "16",
                                                "--repeats", "1", "--nodes", "1", "--isa", "EMU128", "--kernels", "simd,scalar"},
                               d / "err");
    BOOST_TEST(r.status == 0, r.err);
    std::ifstream in(d / "k.csv");
    std::vector<std::string> rows;
    for (std::string line; std::getline(in, line);) rows.push_back(line);
    BOOST_TEST_REQUIRE(rows.size() == 4u);  // header, scalar, simd, one node
    BOOST_TEST(rows[1].find(",EMU128,scalar,") != std::string::npos, rows[1]);
    BOOST_TEST(rows[2].find(",EMU128,simd,") != std::string::npos, rows[2]);
}

BOOST_AUTO_TEST_CASE(a_rename_that_fails_names_its_own_errno_and_leaves_no_temporary) {
    temp_dir d;
    fs::create_directories(d / "s/synth_001.nrrd");  // a directory where the second step goes
    const auto r = run_tvvr({"synth", "-o", (d / "s").string(), "--size", "8", "--steps", "3"}, d / "err");
    BOOST_TEST(r.status == 1);
    BOOST_TEST(lines_of(r.err) == 1u, r.err);
    BOOST_TEST(r.err.find("synth_001.nrrd: cannot rename the finished file into place: Is a directory") != std::string::npos, r.err);
    for (const auto& e : fs::directory_iterator(d / "s"))  // no temporary (".synth_001.nrrd.XXXXXX.tmp") left
        BOOST_TEST(e.path().filename().string().find(".tmp") == std::string::npos, e.path());
}

BOOST_AUTO_TEST_CASE(output_to_a_full_standard_output_is_an_error) {
    temp_dir d;
    const auto s = run_tvvr({"synth", "-o", (d / "in").string(), "--size", "8", "--steps", "2"}, d / "err");
    BOOST_TEST_REQUIRE(s.status == 0, s.err);
    // /dev/full fails every write with ENOSPC, as a file on a full disk does: `info > f` exited 0.
    // (Given in the child: the harness would read its stdout file back, and /dev/full reads
    // as zeros without end.)
    const auto r = run_tvvr({"info", (d / "in").string()}, d / "err", [] {
        const int fd = ::open("/dev/full", O_WRONLY);
        ::dup2(fd, 1);
    });
    BOOST_TEST(r.status == 1);
    BOOST_TEST(lines_of(r.err) == 1u, r.err);
    BOOST_TEST(r.err.find("tvvr: standard output: cannot write: No space left on device") != std::string::npos, r.err);
}

BOOST_AUTO_TEST_CASE(synth_convert_and_a_movie_on_a_full_disk_leave_nothing_partial, *boost::unit_test::precondition(can_mount_tmpfs)) {
    temp_dir d;
    const auto s = run_tvvr({"synth", "-o", (d / "in").string(), "--size", "24", "--steps", "3"}, d / "err");
    BOOST_TEST_REQUIRE(s.status == 0, s.err);
    const full_disk disk(d / "full");
    disk.fill();
    auto left = [&] {
        std::vector<std::string> v;
        for (const auto& e : fs::recursive_directory_iterator(disk.dir))
            if (e.path().filename() != "filler" && !e.is_directory()) v.push_back(e.path().filename().string());
        return v;
    };
    struct run {
        std::vector<std::string> args;
        std::string expect;
    };
    const std::vector<run> runs = {
        {{"synth", "-o", (disk.dir / "syn").string(), "--size", "24", "--steps", "3"}, // synth takes the directory's lock first: its pid is the first write to fail.
         "syn/.tvvr.lock: cannot write the output directory's lock file: No space left on device"},
        {{"convert", (d / "in").string(), "-o", (disk.dir / "store").string(), "--bricks", "2"}, "No space left on device"},
        {{"render", (d / "in").string(), "-o", (d / "frames").string(), "-q", "-P", "1", "--format", "png", "--image", "64x64",
          "--movie", (disk.dir / "m.mp4").string()},
         "No space left on device"},
    };
    for (const auto& r : runs) {
        const auto x = run_tvvr(r.args, d / "err");
        BOOST_TEST_CONTEXT("tvvr " << r.args[0] << ": " << x.err) {
            BOOST_TEST(x.status == 1);
            BOOST_TEST(lines_of(x.err) == 1u);
            BOOST_TEST(x.err.find(r.expect) != std::string::npos);
            BOOST_TEST(left().empty());  // no truncated step, no temporary store, no half movie
        }
    }
}

BOOST_AUTO_TEST_SUITE_END()
