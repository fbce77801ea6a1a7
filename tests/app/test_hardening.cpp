// Hardening (issue 15) through the real binaries: usage errors exit 2 with the subcommand's
// hint, versions, gzip members, convert that replaces a store whole, writes that fail leaving
// nothing, the model refusing what it cannot compute, progress in a log; control files read
// bounded and --crf within its codec's bounds (issue 31). Memory running out:
// test_memory.cpp.
#include <boost/test/unit_test.hpp>

#include <signal.h>
#include <sys/stat.h>
#include <sys/resource.h>

#include <algorithm>
#include <chrono>
#include <cstdint>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <functional>
#include <map>
#include <string>
#include <thread>
#include <vector>

#include "support/files.hpp"
#include "support/full_disk.hpp"
#include "support/spawn.hpp"
#include "support/temp_dir.hpp"
#include "app_helpers.hpp"

namespace fs = std::filesystem;
using tvvr::test::can_mount_tmpfs;
using tvvr::test::full_disk;
using tvvr::test::read_all;
using tvvr::test::snapshot;
using tvvr::test::temp_dir;
using tvvr::testing::child_result;
using tvvr::testing::run_program;
using tvvr::testing::run_tvvr;
using namespace tvvr::test::app;

namespace {

fs::path bad_data(const std::string& name) {
    const char* src = std::getenv("TVVR_SOURCE_DIR");
    BOOST_TEST_REQUIRE(src != nullptr);
    return fs::path(src) / "tests/data/bad" / name;
}

std::string bench_binary() {
    const char* dir = std::getenv("TVVR_BUILD_DIR");
    return std::string(dir ? dir : "build") + "/tvvr-bench";
}

// A file-size limit makes every write past `bytes` fail with EFBIG, as a full disk fails.
std::function<void()> file_size_limit(rlim_t bytes) {
    return [bytes] {
        signal(SIGXFSZ, SIG_IGN);
        rlimit lim{bytes, bytes};
        setrlimit(RLIMIT_FSIZE, &lim);
    };
}

}  // namespace

BOOST_AUTO_TEST_SUITE(hardening)

BOOST_AUTO_TEST_CASE(a_usage_error_exits_2_with_one_line_and_the_subcommands_help_hint) {
    temp_dir d;
    struct usage {
        std::vector<std::string> args;
        std::string hint;
    };
    const std::vector<usage> cases = {
        {{"render", "x.nrrd", "--colour", "red"}, "(see tvvr render --help)"},
        {{"render", "-o", "out"}, "(see tvvr render --help)"},
        {{"synth"}, "(see tvvr synth --help)"},
        {{"model", "predict", "-P", "two"}, "(see tvvr model predict --help)"},
        {{}, "(see tvvr --help)"},
    };
    for (const auto& c : cases) {
        const child_result r = run_tvvr(c.args, d / "err");
        BOOST_TEST_CONTEXT("tvvr " << (c.args.empty() ? "" : c.args[0]) << ": " << r.err) {
            BOOST_TEST(r.status == 2);
            BOOST_TEST(lines_of(r.err) == 1u);
            BOOST_TEST(r.err.rfind("tvvr: ", 0) == 0u);
            BOOST_TEST(r.err.find(c.hint) != std::string::npos);
        }
    }
    // A runtime error keeps status 1.
    BOOST_TEST(run_tvvr({"info", "no_such.nrrd"}, d / "err").status == 1);
}

BOOST_AUTO_TEST_CASE(dash_V_and_version_print_the_version_of_both_binaries) {
    temp_dir d;
    for (const std::string& bin : {tvvr::testing::tvvr_binary().string(), bench_binary()}) {
        const std::string name = fs::path(bin).filename().string();
        const child_result a = run_program(bin, {"--version"}, d / "err", d / "out");
        const child_result b = run_program(bin, {"-V"}, d / "err", d / "out");
        BOOST_TEST_CONTEXT(name << ": '" << a.out << "' / '" << b.out << "'") {
            BOOST_TEST(a.status == 0);
            BOOST_TEST(b.status == 0);
            BOOST_TEST(a.out.rfind(name + " 0.", 0) == 0u);
            BOOST_TEST(a.out == b.out);
            BOOST_TEST(a.err.empty());
        }
    }
    const child_result u = run_program(bench_binary(), {"--no-such-option"}, d / "err");
    BOOST_TEST(u.status == 2, u.err);
    BOOST_TEST(lines_of(u.err) == 1u, u.err);
}

BOOST_AUTO_TEST_CASE(a_two_member_gzip_step_renders_exactly_as_the_same_voxels_raw) {
    temp_dir d;
    // gzip_two_members.nrrd holds bytes (7 i) mod 256 of an 8^3 uint8 volume in two members.
    std::string raw = "NRRD0004\ntype: uchar\ndimension: 3\nsizes: 8 8 8\nencoding: raw\n\n";
    for (int i = 0; i < 512; ++i) raw += static_cast<char>((i * 7) % 256);
    d.write("raw.nrrd", raw);
    const std::vector<std::string> opts = {"--format", "png", "--image", "48x48", "-P", "1", "-q", "--range", "0,255"};
    auto render = [&](const fs::path& in, const std::string& out) {
        std::vector<std::string> a = {"render", in.string(), "-o", (d / out).string()};
        a.insert(a.end(), opts.begin(), opts.end());
        const auto r = run_tvvr(a, d / "err");
        BOOST_TEST_REQUIRE(r.status == 0, r.err);
        auto files = snapshot(d / out);
        BOOST_TEST(files.erase("tvvr_run.json") == 1u);  // the manifests differ: another series
        return files;
    };
    const auto gz = render(bad_data("gzip_two_members.nrrd"), "gz");
    const auto plain = render(d / "raw.nrrd", "raw");
    BOOST_TEST(gz.size() >= 1u);
    BOOST_TEST((gz == plain));
}

BOOST_AUTO_TEST_CASE(a_convert_that_fails_midway_leaves_the_old_store_as_it_was) {
    temp_dir d;
    synth(d, "in", "8", "u8", 4);
    BOOST_TEST_REQUIRE(run_tvvr({"convert", (d / "in").string(), "-o", (d / "store").string(), "--bricks", "2"}, d / "err").status == 0);
    const auto before = snapshot(d / "store");
    BOOST_TEST_REQUIRE(before.size() == 5u);  // 4 steps and the index
    // A second series whose third step is an 8^3 uint8 gzip step with a flipped CRC: the convert
    // fails after two steps are written.
    synth(d, "in2", "8", "u8", 4);
    fs::copy_file(bad_data("gzip_crc_flipped.nrrd"), d / "in2/synth_002.nrrd", fs::copy_options::overwrite_existing);
    const auto r = run_tvvr({"convert", (d / "in2").string(), "-o", (d / "store").string(), "--bricks", "4"}, d / "err");
    BOOST_TEST(r.status == 1);
    BOOST_TEST(lines_of(r.err) == 1u, r.err);
    BOOST_TEST(r.err.find("synth_002.nrrd: gzip data are corrupt (incorrect data check)") != std::string::npos, r.err);
    BOOST_TEST((snapshot(d / "store") == before));
    BOOST_TEST(names_with(d.path(), ".store.tmp").empty());
    // and the store still renders
    BOOST_TEST(run_tvvr({"render", (d / "store").string(), "-o", (d / "frames").string(), "-P", "2", "-q", "--no-output"},
                        d / "err").status == 0);
}

BOOST_AUTO_TEST_CASE(a_convert_killed_midway_leaves_the_old_store_or_the_new_never_a_mix) {
    temp_dir d;
    synth(d, "a", "24", "u8", 3);
    synth(d, "b", "48", "f32", 40);
    BOOST_TEST_REQUIRE(run_tvvr({"convert", (d / "a").string(), "-o", (d / "store").string(), "--bricks", "2"}, d / "err").status == 0);
    const auto old_store = snapshot(d / "store");
    bool killed_midway = false;
    const auto r = run_tvvr({"convert", (d / "b").string(), "-o", (d / "store").string(), "--bricks", "4"}, d / "err", {},
                            [&](pid_t pid) {
                                // Kill it as soon as its temporary holds a step file.
                                const auto give_up = std::chrono::steady_clock::now() + std::chrono::seconds(30);
                                while (std::chrono::steady_clock::now() < give_up) {
                                    const auto tmp = names_with(d.path(), ".store.tmp-");
                                    if (!tmp.empty() && fs::exists(d / (tmp[0] + "/step_0000.bricks"))) {
                                        killed_midway = kill(pid, SIGKILL) == 0;
                                        break;
                                    }
                                    std::this_thread::sleep_for(std::chrono::microseconds(200));
                                }
                            });
    BOOST_WARN_MESSAGE(killed_midway && r.signal == SIGKILL, "the convert ended before the kill; only the end state is checked");
    const auto now = snapshot(d / "store");
    if (r.signal == SIGKILL) BOOST_TEST((now == old_store));
    // The next convert removes the dead one's temporary and replaces the store whole.
    BOOST_TEST_REQUIRE(run_tvvr({"convert", (d / "b").string(), "-o", (d / "store").string(), "--bricks", "4"}, d / "err").status == 0);
    BOOST_TEST(names_with(d.path(), ".store.tmp").empty());
    const auto fresh = snapshot(d / "store");
    BOOST_TEST(fresh.size() == 41u);
    BOOST_TEST(fresh.count("step_0039.bricks") == 1u);
}

BOOST_AUTO_TEST_CASE(a_convert_replaces_a_store_whole_and_never_a_folder_of_other_files) {
    temp_dir d;
    synth(d, "six", "8", "u8", 6);
    synth(d, "three", "8", "u8", 3);
    BOOST_TEST_REQUIRE(run_tvvr({"convert", (d / "six").string(), "-o", (d / "store").string(), "--bricks", "2"}, d / "err").status == 0);
    BOOST_TEST_REQUIRE(run_tvvr({"convert", (d / "three").string(), "-o", (d / "store/"), "--bricks", "2"}, d / "err").status == 0);
    const auto s = snapshot(d / "store");
    BOOST_TEST(s.size() == 4u);  // no step_0003..5 of the old store
    BOOST_TEST(s.count("step_0005.bricks") == 0u);
    // A folder that holds something else is refused, and kept.
    fs::create_directory(d / "mine");
    d.write("mine/notes.txt", "keep me");
    const auto r = run_tvvr({"convert", (d / "three").string(), "-o", (d / "mine").string(), "--bricks", "2"}, d / "err");
    BOOST_TEST(r.status == 1);
    BOOST_TEST(r.err.find("mine: holds 'notes.txt', which is not part of a bricked store") != std::string::npos, r.err);
    BOOST_TEST(read_all(d / "mine/notes.txt") == "keep me");
}

BOOST_AUTO_TEST_CASE(synth_on_a_full_disk_leaves_no_truncated_step_and_no_temporary) {
    temp_dir d;
    // 16^3 float steps are 16 kB, more than the file-size limit (per file; stderr's line fits).
    const auto r = run_tvvr({"synth", "-o", (d / "s").string(), "--size", "16", "--type", "f32", "--steps", "3"}, d / "err",
                            file_size_limit(10000));
    BOOST_TEST(r.status == 1);
    BOOST_TEST(lines_of(r.err) == 1u, r.err);
    BOOST_TEST(r.err.find("synth_000.nrrd: cannot write: File too large") != std::string::npos, r.err);
    BOOST_TEST(snapshot(d / "s").empty());
    BOOST_TEST(fs::is_empty(d / "s"));  // no temporary either
}

BOOST_AUTO_TEST_CASE(metrics_and_summary_writes_that_fail_leave_no_temporary_and_no_empty_file,
                     *boost::unit_test::precondition(can_mount_tmpfs)) {
    temp_dir d;
    synth(d, "in", "8", "u8", 2);
    const full_disk disk(d / "full");
    const auto sum = disk.dir / "sum.csv";
    BOOST_TEST_REQUIRE(run_tvvr({"render", (d / "in").string(), "-o", (d / "o1").string(), "--no-output", "-P", "1", "-q",
                                 "--summary", sum.string()}, d / "err").status == 0);
    const std::string before = read_all(sum);
    disk.fill();
    for (const std::string& opt : {"--summary", "--metrics"}) {
        const auto file = disk.dir / "m.csv";
        const auto r = run_tvvr({"render", (d / "in").string(), "-o", (d / "out").string(), "--no-output", "-P", "1", "-q",
                                 opt, file.string()},
                                d / "err");
        BOOST_TEST_CONTEXT(opt << ": " << r.err) {
            BOOST_TEST(r.status == 1);
            BOOST_TEST(lines_of(r.err) == 1u);
            BOOST_TEST(r.err.find("m.csv: cannot write: No space left on device") != std::string::npos);
            BOOST_TEST(!fs::exists(file));
            BOOST_TEST(names_with(disk.dir, ".m.csv").empty());
        }
    }
    // Appending to a summary that is there: the failed row leaves the file as it was. (The row
    // would fit in the file's last tmpfs page, so a file-size limit fails it instead.)
    const auto r = run_tvvr({"render", (d / "in").string(), "-o", (d / "o2").string(), "--no-output", "-P", "1", "-q",
                             "--summary", sum.string()},
                            d / "err", file_size_limit(before.size() + 20));
    BOOST_TEST(r.status == 1, r.err);
    BOOST_TEST(r.err.find("sum.csv: cannot write") != std::string::npos, r.err);
    BOOST_TEST(read_all(sum) == before);
}

BOOST_AUTO_TEST_CASE(on_error_skip_covers_the_range_scan_and_a_run_that_skipped_every_step_fails) {
    temp_dir d;
    // Three 8^3 uint8 steps; the middle one's gzip CRC is wrong. No header range: the range is
    // scanned from steps 0, 1 and 2, and step 1 cannot be read.
    fs::create_directory(d / "some");
    std::string raw = "NRRD0004\ntype: uchar\ndimension: 3\nsizes: 8 8 8\nencoding: raw\n\n" + std::string(512, '\x40');
    d.write("some/s_0.nrrd", raw);
    fs::copy_file(bad_data("gzip_crc_flipped.nrrd"), d / "some/s_1.nrrd");
    d.write("some/s_2.nrrd", raw);
    const auto r = run_tvvr({"render", (d / "some").string(), "-o", (d / "o1").string(), "-P", "2", "-q", "--format", "png",
                             "--on-error", "skip"}, d / "err");
    BOOST_TEST(r.status == 0, r.err);
    BOOST_TEST(r.err.find("skipped step 1: ") != std::string::npos, r.err);
    BOOST_TEST(snapshot(d / "o1").size() == 3u);  // two frames and the manifest
    // Every step unreadable: exit 1 with one line saying so, after the line per skipped step.
    fs::create_directory(d / "none");
    for (int i = 0; i < 3; ++i) fs::copy_file(bad_data("gzip_crc_flipped.nrrd"), d / ("none/s_" + std::to_string(i) + ".nrrd"));
    for (const std::string L : {"1", "auto"}) {
        const auto all = run_tvvr({"render", (d / "none").string(), "-o", (d / ("none" + L)).string(), "-P", "2", "-L", L, "-q",
                                   "--on-error", "skip", "--range", "0,255"}, d / "err");
        BOOST_TEST_CONTEXT("-L " << L << ": " << all.err) {
            BOOST_TEST(all.signal == 0);  // -L auto died of SIGSEGV on the empty calibration log
            BOOST_TEST(all.status == 1);
            const std::string last = all.err.substr(all.err.rfind('\n', all.err.size() - 2) + 1);
            // -L auto runs its calibration as the run's first stretch, so it ends like any run.
            BOOST_TEST(last.find("every one of the 3 steps was skipped (--on-error skip)") != std::string::npos);
        }
    }
}

BOOST_AUTO_TEST_CASE(sigint_stops_a_throttled_read_and_a_calibration_with_exit_130, *boost::unit_test::timeout(120)) {
    temp_dir d;
    // 128^3 uint8 steps are 2 MiB: the bandwidth limit's first burst (one chunk) passes, the rest
    // waits at 1 kB/s, for about 17 minutes a step.
    synth(d, "in", "128", "u8", 2);
    auto stop_when_running = [&](int threads) {
        return [threads](pid_t pid) {
            // The nodes' threads exist: the run (or the calibration) has started.
            const auto give_up = std::chrono::steady_clock::now() + std::chrono::seconds(30);
            while (std::chrono::steady_clock::now() < give_up) {
                std::error_code ec;
                int n = 0;
                for (auto it = fs::directory_iterator("/proc/" + std::to_string(pid) + "/task", ec);
                     !ec && it != fs::directory_iterator(); ++it)
                    ++n;
                if (n >= threads) break;
                std::this_thread::sleep_for(std::chrono::milliseconds(5));
            }
            std::this_thread::sleep_for(std::chrono::milliseconds(300));  // into the throttled read
            kill(pid, SIGINT);
        };
    };
    for (const std::string L : {"1", "auto"}) {
        const auto r = run_tvvr({"render", (d / "in").string(), "-o", (d / ("o" + L)).string(), "-P", "2", "-L", L, "--range", "0,1",
                                 "--io-bandwidth", "0.001", "--no-output"},
                                d / "err", {}, stop_when_running(3), std::chrono::seconds(20));
        BOOST_TEST_CONTEXT("-L " << L << ": " << r.err) {
            BOOST_TEST(!r.timed_out);  // a throttled read kept the run alive for ever
            BOOST_TEST(r.signal == 0);  // during -L auto's calibration SIGINT killed the process
            BOOST_TEST(r.status == 130);
            BOOST_TEST(lines_of(r.err) == 1u);
        }
    }
}

BOOST_AUTO_TEST_CASE(the_model_refuses_infinite_times_and_a_simulation_too_large_to_hold) {
    temp_dir d;
    d.write("inf.csv", "group_size,t_io,t_or\n1,0.1,inf\n2,0.1,0.2\n");
    d.write("cal.csv", "group_size,t_io,t_or,t_read\n1,0.1,0.3,0.05\n2,0.08,0.2,0.04\n");
    const auto r = run_tvvr({"model", "predict", "--calibration", (d / "inf.csv").string(), "-P", "2", "-N", "10"}, d / "err");
    BOOST_TEST(r.status == 1);
    BOOST_TEST(r.err.find("inf.csv:2: calibration for group size 1: times must be finite") != std::string::npos, r.err);
    const auto n = run_tvvr({"model", "simulate", "--calibration", (d / "cal.csv").string(), "-P", "2", "-N", "2000000000"}, d / "err");
    BOOST_TEST(n.status == 1);
    BOOST_TEST(n.err.find("-N 2000000000: simulating keeps a record of every frame") != std::string::npos, n.err);
    // A read-ahead deeper than the series is the series' depth: the same numbers, no huge buffer.
    const auto deep = run_program(tvvr::testing::tvvr_binary().string(),
                                  {"model", "simulate", "--calibration", (d / "cal.csv").string(), "-P", "2", "-N", "10", "-K", "2000000000"},
                                  d / "err", d / "deep.out");
    const auto ten = run_program(tvvr::testing::tvvr_binary().string(),
                                 {"model", "simulate", "--calibration", (d / "cal.csv").string(), "-P", "2", "-N", "10", "-K", "10"},
                                 d / "err", d / "ten.out");
    BOOST_TEST(deep.status == 0, deep.err);
    BOOST_TEST(ten.status == 0);
    auto table = [](const std::string& s) { return s.substr(s.find('\n')); };  // the first line names K
    BOOST_TEST(table(deep.out) == table(ten.out));
}

BOOST_AUTO_TEST_CASE(without_a_terminal_progress_is_a_line_per_tenth_of_the_frames_and_q_silences_it) {
    temp_dir d;
    synth(d, "in", "8", "u8", 20);
    // stderr is a file here, as in a batch job's log: whole lines, no carriage returns.
    const auto r = run_tvvr({"render", (d / "in").string(), "-o", (d / "o").string(), "-P", "1", "--image", "16x16"}, d / "err");
    BOOST_TEST_REQUIRE(r.status == 0, r.err);
    BOOST_TEST(r.err.find('\r') == std::string::npos);
    // Every tenth (2 frames) is a line; a slow machine may add one at 10 s.
    BOOST_TEST(r.err.find("tvvr: frame 2/20 (10%), ") != std::string::npos, r.err);
    BOOST_TEST(r.err.find("tvvr: frame 10/20 (50%), ") != std::string::npos, r.err);
    BOOST_TEST(r.err.find("tvvr: frame 20/20 (100%), ") != std::string::npos, r.err);
    BOOST_TEST(lines_of(r.err) >= 10u);
    BOOST_TEST(lines_of(r.err) <= 20u);
    const auto q = run_tvvr({"render", (d / "in").string(), "-o", (d / "o").string(), "-P", "1", "--image", "16x16", "-q"}, d / "err");
    BOOST_TEST(q.status == 0);
    BOOST_TEST(q.err.empty(), q.err);
}

// The other rule of a log's progress: a line when 10 s have passed since the last, although no
// new tenth of the frames is done. 1000 steps of 16 KiB read at 0.03 MB/s (after the throttle's
// first 1 MiB, its burst) reach their first tenth after some 20 s; the run is stopped at 14 s (a
// slow start-up, a sanitizer build's, has 4 s), so a line there can only come from the 10 s rule.
BOOST_AUTO_TEST_CASE(in_a_log_a_slow_run_writes_a_progress_line_every_10_s_between_tenths) {
    temp_dir d;
    synth(d, "in", "16", "f32", 1000);
    const auto r = run_tvvr({"render", (d / "in").string(), "-o", (d / "o").string(), "-P", "1", "--image", "16x16",
                             "--io-bandwidth", "0.03", "--range", "0,1"},
                            d / "err", {},
                            [](pid_t pid) {
                                std::this_thread::sleep_for(std::chrono::seconds(14));
                                kill(pid, SIGINT);
                            },
                            std::chrono::seconds(60));
    BOOST_TEST(!r.timed_out);
    BOOST_TEST(r.status == 130, r.err);
    // "tvvr: frame N/1000 (P%), ..." with P below 10: written by the 10 s rule
    std::size_t lines = 0;
    bool before_first_tenth = false;
    for (std::size_t at = r.err.find("tvvr: frame "); at != std::string::npos; at = r.err.find("tvvr: frame ", at + 1)) {
        ++lines;
        const std::size_t open = r.err.find('(', at);
        if (open != std::string::npos && std::stoi(r.err.substr(open + 1)) < 10) before_first_tenth = true;
    }
    BOOST_TEST(before_first_tenth, r.err);
    BOOST_TEST(lines <= 2u, r.err);  // not a line a frame
}

BOOST_AUTO_TEST_CASE(p_is_bounded_by_the_machine_and_by_the_volume_naming_the_option_to_lower) {
    temp_dir d;
    synth(d, "in", "32", "u8", 1);
    synth(d, "tiny", "3", "u8", 1);
    const auto r = run_tvvr({"render", (d / "in").string(), "--no-output", "-q", "-P", "4096"}, d / "err", {}, {}, std::chrono::seconds(30));
    BOOST_TEST(!r.timed_out);  // it ran for minutes
    BOOST_TEST(r.status == 1);
    BOOST_TEST(lines_of(r.err) == 1u);
    BOOST_TEST(r.err.find("-P 4096: at most ") != std::string::npos, r.err);
    const auto t = run_tvvr({"render", (d / "tiny").string(), "--no-output", "-q", "-P", "32", "-L", "2"}, d / "err");
    BOOST_TEST(t.status == 1);
    BOOST_TEST(t.err.find("-P 32 -L 2: a 3x3x3 volume is too small for groups of 16 nodes (P/L; each node needs a brick of at "
                          "least one voxel); lower -P or raise -L") != std::string::npos,
               t.err);
    // Images count: 64 nodes with 16384x16384 frames would need about 850 GB.
    const auto m = run_tvvr({"render", (d / "in").string(), "--no-output", "-q", "-P", "64", "--image", "16384x16384"}, d / "err");
    BOOST_TEST(m.status == 1);
    BOOST_TEST(m.err.find("bytes of memory (steps ") != std::string::npos, m.err);
    BOOST_TEST(m.err.find("lower -P, --image or -L") != std::string::npos, m.err);
}

BOOST_AUTO_TEST_CASE(every_control_file_that_is_a_fifo_a_device_or_too_large_is_one_line_at_once, *boost::unit_test::timeout(300)) {
    // The manifest was read whole before its 1 MiB check, and `tvvr view --metrics` and a bricked
    // store's index without a bound: a FIFO hung, /dev/zero or an 8 GiB file was read until memory
    // ran out. Each is one line now, within the deadline (20 s: a hang or a read of gigabytes fails
    // it), naming the file and the limit.
    temp_dir d;
    synth(d, "in", "8", "u8", 2);
    const std::string in = (d / "in").string();
    BOOST_TEST_REQUIRE(run_tvvr({"render", in, "-o", (d / "o").string(), "-P", "2", "--image", "16x16", "-q"}, d / "err").status == 0);
    const std::string manifest = read_all(d / "o/tvvr_run.json");
    const auto converted = run_tvvr({"convert", in, "-o", (d / "store").string(), "--bricks", "2"}, d / "err");
    BOOST_TEST_REQUIRE(converted.status == 0, converted.err);
    auto fifo = [](const fs::path& p) { BOOST_TEST_REQUIRE(mkfifo(p.c_str(), 0644) == 0); };
    auto sparse = [](const fs::path& p, std::uintmax_t bytes) {  // holes: no disk, no memory
        std::ofstream(p.string()).put('{');
        fs::resize_file(p, bytes);
    };
    constexpr std::uintmax_t eight_gib = std::uintmax_t{8} << 30;
    struct kind {
        std::string what;  // the file's kind in the message
        std::function<std::vector<std::string>(const fs::path&)> args;
    };
    const std::vector<kind> kinds = {
        {"a tvvr run manifest",  // the output directory's: the frames are then another run's
         [&](const fs::path& f) {
             fs::remove(d / "o/tvvr_run.json");
             if (f != d / "o/tvvr_run.json") fs::create_symlink(f, d / "o/tvvr_run.json");
             return std::vector<std::string>{"render", in, "-o", (d / "o").string(), "-P", "2", "--image", "16x16", "-q"};
         }},
        {"a preset name or a ParaView colour-map JSON file",
         [&](const fs::path& f) { return std::vector<std::string>{"render", in, "-o", (d / "t").string(), "-q", "--tf", f.string()}; }},
        {"a camera path (JSON)",
         [&](const fs::path& f) { return std::vector<std::string>{"render", in, "-o", (d / "t").string(), "-q", "--camera-path", f.string()}; }},
        {"a CSV file",  // tvvr view's metrics
         [&](const fs::path& f) { return std::vector<std::string>{"view", (d / "o").string(), "--metrics", f.string()}; }},
        {"a CSV file",  // tvvr model's calibration
         [&](const fs::path& f) {
             return std::vector<std::string>{"model", "predict", "--calibration", f.string(), "-P", "2", "-N", "4"};
         }},
        {"a tvvr bricked store index (JSON)",  // a convert's bricked.json, read by info and render
         [&](const fs::path& f) {
             fs::remove(d / "store/bricked.json");
             fs::create_symlink(f, d / "store/bricked.json");
             return std::vector<std::string>{"info", (d / "store").string()};
         }},
    };
    struct file {
        std::string name;
        std::function<void(const fs::path&)> make;
        std::string problem;
    };
    const std::vector<file> files = {
        {"a FIFO", fifo, "is not a regular file (a FIFO, socket or device), expected "},
        {"/dev/zero", [](const fs::path& p) { fs::create_symlink("/dev/zero", p); }, "is not a regular file (a FIFO, socket or device), expected "},
        {"8 GiB", [&](const fs::path& p) { sparse(p, eight_gib); }, "larger than "},
    };
    int n = 0;
    for (const auto& k : kinds)
        for (const auto& f : files) {
            const fs::path p = d / ("control_" + std::to_string(n++));
            f.make(p);
            const bool is_manifest = k.what == "a tvvr run manifest";
            const bool is_index = k.what == "a tvvr bricked store index (JSON)";
            const fs::path named = is_manifest ? d / "o/tvvr_run.json" : is_index ? d / "store/bricked.json" : p;
            const auto r = run_tvvr(k.args(p), d / "err", {}, {}, std::chrono::seconds(20));
            BOOST_TEST_CONTEXT(k.what << ", " << f.name << ": " << r.err) {
                BOOST_TEST(!r.timed_out);
                BOOST_TEST(r.status == 1);
                BOOST_TEST(lines_of(r.err) == 1u);
                BOOST_TEST(r.err.find(named.string() + ": " + f.problem) != std::string::npos);
                if (f.problem == "larger than ") BOOST_TEST(r.err.find(", the limit for " + k.what) != std::string::npos);
                else BOOST_TEST(r.err.find(f.problem + k.what) != std::string::npos);
                if (is_manifest) BOOST_TEST(r.err.find("holds 2 frames of another run (") != std::string::npos);
            }
            fs::remove(p);
        }
    // The manifest's limit itself: 1 MiB (its own run's, padded with blanks) is read, one byte
    // more is refused.
    std::string padded = manifest;
    padded.insert(padded.size() - 1, (std::size_t{1} << 20) - manifest.size(), ' ');
    BOOST_TEST_REQUIRE(padded.size() == std::size_t{1} << 20);
    fs::remove(d / "o/tvvr_run.json");
    d.write("o/tvvr_run.json", padded);
    const std::vector<std::string> again = {"render", in, "-o", (d / "o").string(), "-P", "2", "--image", "16x16", "-q"};
    const auto at_limit = run_tvvr(again, d / "err");
    BOOST_TEST(at_limit.status == 0, at_limit.err);
    d.write("o/tvvr_run.json", padded + " ");
    const auto over = run_tvvr(again, d / "err");
    BOOST_TEST(over.status == 1);
    BOOST_TEST(over.err.find("tvvr_run.json: larger than 1 MiB, the limit for a tvvr run manifest") != std::string::npos, over.err);
    // A calibration cache that is a FIFO is ignored with a warning, and the run goes on.
    const std::string cache = (d / "cache").string();
    auto with_cache = [cache] { setenv("XDG_CACHE_HOME", cache.c_str(), 1); };
    const std::vector<std::string> auto_l = {"render", in, "-o", (d / "a").string(), "-P", "2", "-L", "auto", "--image", "16x16", "-q"};
    BOOST_TEST_REQUIRE(run_tvvr(auto_l, d / "err", with_cache).status == 0);
    std::vector<fs::path> cached;
    for (const auto& e : fs::directory_iterator(d / "cache/tvvr")) cached.push_back(e.path());
    BOOST_TEST_REQUIRE(cached.size() == 1u);
    fs::remove(cached[0]);
    fifo(cached[0]);
    fs::remove_all(d / "a");
    const auto cached_fifo = run_tvvr(auto_l, d / "err", with_cache, {}, std::chrono::seconds(20));
    BOOST_TEST(!cached_fifo.timed_out);
    BOOST_TEST(cached_fifo.status == 0, cached_fifo.err);
    BOOST_TEST(cached_fifo.err.find(cached[0].string() + ": unreadable (" + cached[0].string() + ": is not a regular file") != std::string::npos,
               cached_fifo.err);
}

BOOST_AUTO_TEST_CASE(crf_outside_its_codecs_bounds_is_a_usage_error) {
    // --crf -1 and 52 were taken for H.264 (libx264 takes 0 to 51; VP9 0 to 63).
    temp_dir d;
    synth(d, "in", "8", "u8", 2);
    struct c {
        std::string movie, crf;
        int status;
        std::string why;
    };
    const std::vector<c> cases = {
        {"m.mp4", "-1", 2, "--crf -1: expected 0 to 51 for H.264"},
        {"m.mp4", "52", 2, "--crf 52: expected 0 to 51 for H.264"},
        {"m.webm", "64", 2, "--crf 64: expected 0 to 63 for VP9"},
        {"m.webm", "-1", 2, "--crf -1: expected 0 to 63 for VP9"},
        {"m.mp4", "23.5", 2, "--crf 23.5: expected an integer"},
        {"", "20", 2, "--crf 20: sets the quality of a --movie; give --movie FILE too"},
        {"m.mp4", "51", 0, ""},
        {"m.mp4", "0", 0, ""},
        {"m.webm", "63", 0, ""},
    };
    for (const auto& x : cases) {
        fs::remove_all(d / "o");
        std::vector<std::string> a = {"render", (d / "in").string(), "-o", (d / "o").string(), "-P", "2", "--image", "16x16", "-q", "--crf", x.crf};
        if (!x.movie.empty()) a.insert(a.end(), {"--movie", (d / "o" / x.movie).string()});
        const auto r = run_tvvr(a, d / "err");
        BOOST_TEST_CONTEXT(x.movie << " --crf " << x.crf << ": " << r.err) {
            BOOST_TEST(r.status == x.status);
            if (x.status == 0) {
                BOOST_TEST(fs::file_size(d / "o" / x.movie) > 100u);
            } else {
                BOOST_TEST(lines_of(r.err) == 1u);
                BOOST_TEST(r.err.find("tvvr: " + x.why) == 0u);
                BOOST_TEST(r.err.find("(see tvvr render --help)") != std::string::npos);
                BOOST_TEST(!fs::exists(d / "o"));
            }
        }
    }
    // explore writes no movie, but the render command line it offers carries --movie and --crf:
    // they are refused as render refuses them, before it listens (it took --crf 52 and served).
    for (const auto& x : cases) {
        if (x.status == 0) continue;
        std::vector<std::string> a = {"explore", (d / "in").string(), "--image", "16x16", "--crf", x.crf};
        if (!x.movie.empty()) a.insert(a.end(), {"--movie", x.movie});
        const auto r = run_tvvr(a, d / "err", {}, {}, std::chrono::seconds(20));
        BOOST_TEST_CONTEXT("explore " << x.movie << " --crf " << x.crf << ": " << r.err) {
            BOOST_TEST(!r.timed_out);
            BOOST_TEST(r.status == 2);
            BOOST_TEST(lines_of(r.err) == 1u);
            BOOST_TEST(r.err.find("tvvr: " + x.why) == 0u);
            BOOST_TEST(r.err.find("(see tvvr explore --help)") != std::string::npos);
        }
    }
}

BOOST_AUTO_TEST_SUITE_END()
