// SIGINT and SIGTERM stop every run within a bounded time (issue 15), through the real binary:
// a long ray cast, many nodes with large images, -L auto's calibration, start-up, tvvr convert
// and tvvr synth; SIGHUP as SIGTERM (issue 31). Each run would take minutes (or leave a temporary) without the stop; the
// deadlines only catch a hang, no time is asserted.
#include <boost/test/unit_test.hpp>

#include <signal.h>

#include <algorithm>
#include <chrono>
#include <filesystem>
#include <fstream>
#include <string>
#include <thread>
#include <vector>

#include "support/files.hpp"
#include "support/spawn.hpp"
#include "support/temp_dir.hpp"
#include "app_helpers.hpp"

namespace fs = std::filesystem;
using tvvr::test::app::lines_of;
using tvvr::test::app::synth;
using tvvr::test::read_all;
using tvvr::test::snapshot;
using tvvr::test::temp_dir;
using tvvr::testing::child_result;
using tvvr::testing::run_tvvr;
using clock_type = std::chrono::steady_clock;

namespace {

int threads_of(pid_t pid) {
    std::error_code ec;
    int n = 0;
    for (auto it = fs::directory_iterator("/proc/" + std::to_string(pid) + "/task", ec); !ec && it != fs::directory_iterator(); ++it)
        ++n;
    return n;
}

// Whether tvvr has its own SIGINT handler yet (SigCgt in /proc/PID/status): before it, the
// dynamic loader is still mapping libraries, and nothing can catch a signal.
bool catches_sigint(pid_t pid) {
    std::ifstream f("/proc/" + std::to_string(pid) + "/status");
    std::string line;
    while (std::getline(f, line))
        if (line.rfind("SigCgt:", 0) == 0) return (std::stoull(line.substr(7), nullptr, 16) >> (SIGINT - 1)) & 1u;
    return false;
}

// Whether tvvr catches `sig` yet (SigCgt), and whether it ignores it (SigIgn).
bool signal_bit(pid_t pid, const char* field, int sig) {
    std::ifstream f("/proc/" + std::to_string(pid) + "/status");
    std::string line;
    while (std::getline(f, line))
        if (line.rfind(field, 0) == 0) return (std::stoull(line.substr(7), nullptr, 16) >> (sig - 1)) & 1u;
    return false;
}

// Waits (30 s at most) until `ready(pid)`, then `settle` longer, then sends `sig`.
template <class Ready>
std::function<void(pid_t)> signal_when(Ready ready, std::chrono::milliseconds settle, int sig) {
    return [=](pid_t pid) {
        const auto give_up = clock_type::now() + std::chrono::seconds(30);
        while (clock_type::now() < give_up && !ready(pid)) std::this_thread::sleep_for(std::chrono::milliseconds(2));
        std::this_thread::sleep_for(settle);
        kill(pid, sig);
    };
}

// Names in `dir` that contain ".tmp" (temporaries left behind).
std::vector<std::string> temporaries_in(const fs::path& dir) {
    std::vector<std::string> v;
    for (const auto& e : fs::recursive_directory_iterator(dir))
        if (e.path().filename().string().find(".tmp") != std::string::npos) v.push_back(e.path().string());
    return v;
}

}  // namespace

BOOST_AUTO_TEST_SUITE(signals)

BOOST_AUTO_TEST_CASE(a_signal_stops_a_long_ray_cast_many_nodes_and_a_calibration_with_128_plus_the_signal,
                     *boost::unit_test::timeout(180)) {
    temp_dir d;
    synth(d, "in", "48", "f32", 2);
    // A 1024x1024 frame at 0.02 voxels a sample through a 48^3 volume is about 4e9 samples, a
    // minute or more here: the ray caster must see the stop between rows (it was never told of it,
    // and a 12 s frame ran to its end). With 16 nodes, each one's partial image (16 MB, allocated
    // and cleared) kept a stopped run alive for seconds.
    struct run {
        std::vector<std::string> args;
        int sig;
        int threads;  // the nodes and the host exist: the run has started
    };
    const std::vector<std::string> frame = {"--image", "1024x1024", "--step", "0.02", "--ert", "1", "--no-output", "--range", "0,1"};
    const std::vector<run> runs = {
        {{"-P", "2"}, SIGINT, 3},
        {{"-P", "16"}, SIGTERM, 17},
        {{"-P", "2", "-L", "auto", "--recalibrate"}, SIGINT, 3},  // the calibration's first frames
    };
    for (const auto& r : runs) {
        std::vector<std::string> a = {"render", (d / "in").string(), "-o", (d / "o").string()};
        a.insert(a.end(), r.args.begin(), r.args.end());
        a.insert(a.end(), frame.begin(), frame.end());
        const auto res = run_tvvr(a, d / "err", {},
                                  signal_when([&](pid_t pid) { return threads_of(pid) >= r.threads; }, std::chrono::milliseconds(500), r.sig),
                                  std::chrono::seconds(40));
        BOOST_TEST_CONTEXT(r.args[1] << " " << (r.args.size() > 2 ? r.args[3] : "") << ": " << res.err) {
            BOOST_TEST(!res.timed_out);  // the frame ran on to its end
            BOOST_TEST(res.signal == 0);
            BOOST_TEST(res.status == 128 + r.sig);
            // The last line says so (16 nodes on 2 cores add a line about sharing them before it).
            BOOST_TEST(lines_of(res.err) <= 2u);
            const std::string last = res.err.substr(res.err.rfind('\n', res.err.size() - 2) + 1);
            BOOST_TEST(last.rfind("tvvr: stopped by signal " + std::to_string(r.sig), 0) == 0u);
        }
    }
}

BOOST_AUTO_TEST_CASE(a_signal_during_start_up_exits_with_one_line_for_every_subcommand) {
    temp_dir d;
    synth(d, "in", "8", "u8", 2);
    // As soon as tvvr catches the signal (its first action in main): one line, 128 + the signal,
    // never death by the signal. The model's simulation of 3 10^6 frames runs a second or two.
    d.write("cal.csv", "group_size,t_io,t_or,t_read\n1,0.1,0.3,0.05\n2,0.08,0.2,0.04\n");
    // Two 128^3 steps without a min/max in their headers: the range scan reads them at 1 kB/s.
    fs::create_directory(d / "scan");
    const std::string head = "NRRD0004\ntype: uchar\ndimension: 3\nsizes: 128 128 128\nencoding: raw\n\n";
    for (const char* n : {"scan/a.nrrd", "scan/b.nrrd"}) d.write(n, head + std::string(128 * 128 * 128, '\x20'));
    const std::vector<std::vector<std::string>> commands = {
        // 2 MB steps at 1 kB/s (the token bucket's burst lets a small step through at once).
        {"render", (d / "scan").string(), "-o", (d / "o").string(), "-P", "2", "--io-bandwidth", "0.001", "--range", "0,1"},
        {"render", (d / "scan").string(), "-o", (d / "o").string(), "-P", "2", "--io-bandwidth", "0.001"},  // in the scan
        {"info", (d / "in").string()},
        {"model", "simulate", "--calibration", (d / "cal.csv").string(), "-P", "2", "-N", "3000000"},
    };
    for (const auto& c : commands) {
        const auto settle = std::chrono::milliseconds(c[1] == (d / "scan").string() && c.back() != "0,1" ? 300 : 0);  // in the scan
        const auto r = run_tvvr(c, d / "err", {}, signal_when(catches_sigint, settle, SIGINT), std::chrono::seconds(30));
        BOOST_TEST_CONTEXT("tvvr " << c[0] << ": " << r.err) {
            BOOST_TEST(!r.timed_out);
            BOOST_TEST(r.signal == 0);
            if (r.status != 0) {  // `info` of two 8^3 steps may end before the signal lands
                BOOST_TEST(r.status == 130);
                BOOST_TEST(lines_of(r.err) == 1u);
                // Before the pipeline starts, or (the render's start-up is its reads at 1 kB/s)
                // once it runs: both say so in one line.
                BOOST_TEST((r.err.rfind("tvvr: stopped by signal 2 (SIGINT)", 0) == 0u ||
                            r.err.rfind("tvvr: stopped by signal 2: frames in flight were dropped", 0) == 0u));
            }
        }
    }
    BOOST_TEST(!fs::exists(d / "o"));  // stopped before the first frame: nothing made, the directory neither
    // Once the nodes run (the first step's read at 1 kB/s takes half an hour): the directory the
    // run made, its lock file and manifest go with the stop.
    const auto r = run_tvvr(commands[0], d / "err", {},
                            signal_when([](pid_t pid) { return threads_of(pid) >= 3; }, std::chrono::milliseconds(100), SIGINT),
                            std::chrono::seconds(30));
    BOOST_TEST_CONTEXT("tvvr render, nodes running: " << r.err) {
        BOOST_TEST(r.status == 130);
        BOOST_TEST(r.err.rfind("tvvr: stopped by signal 2: frames in flight were dropped", 0) == 0u);
        BOOST_TEST(!fs::exists(d / "o"));
    }
}

BOOST_AUTO_TEST_CASE(a_signal_during_convert_or_synth_exits_128_plus_it_and_leaves_the_old_store_and_no_temporary) {
    temp_dir d;
    synth(d, "small", "8", "u8", 2);
    synth(d, "big", "96", "f32", 24);  // 3.5 MB a step: long enough to be stopped midway
    BOOST_TEST_REQUIRE(run_tvvr({"convert", (d / "small").string(), "-o", (d / "store").string(), "--bricks", "2"}, d / "err").status == 0);
    const auto old_store = snapshot(d / "store");
    auto step_in_temporary = [&](pid_t) {
        for (const auto& e : fs::directory_iterator(d.path()))
            if (e.path().filename().string().find(".tmp-") != std::string::npos && fs::exists(e.path() / "step_0000.bricks")) return true;
        return false;
    };
    for (const int sig : {SIGINT, SIGTERM}) {
        for (const std::string out : {"store", "new"}) {  // over an old store, and into a new directory
            const auto r = run_tvvr({"convert", (d / "big").string(), "-o", (d / out).string(), "--bricks", "4"}, d / "err", {},
                                    signal_when(step_in_temporary, std::chrono::milliseconds(0), sig));
            BOOST_TEST_CONTEXT("convert -o " << out << ", signal " << sig << ": " << r.err) {
                BOOST_TEST(r.signal == 0);  // it died of the signal, leaving its temporary store
                if (r.status == 0) continue;  // it finished first (a fast machine): nothing to check
                BOOST_TEST(r.status == 128 + sig);
                BOOST_TEST(lines_of(r.err) == 1u);
                BOOST_TEST(r.err.find("stopped by signal") != std::string::npos);
                BOOST_TEST(temporaries_in(d.path()).empty());
                if (out == "store") BOOST_TEST((snapshot(d / "store") == old_store));
                if (out == "new") BOOST_TEST(!fs::exists(d / "new"));
            }
            fs::remove_all(d / "new");
        }
    }
    // synth: the steps written stay whole, the one being written goes.
    const auto r = run_tvvr({"synth", "-o", (d / "s").string(), "--size", "96", "--type", "f32", "--steps", "24"}, d / "err", {},
                            signal_when([&](pid_t) { return fs::exists(d / "s/synth_001.nrrd"); }, std::chrono::milliseconds(0), SIGINT));
    BOOST_TEST(r.signal == 0, r.err);
    BOOST_TEST(r.status == 130, r.err);
    BOOST_TEST(lines_of(r.err) == 1u, r.err);
    BOOST_TEST(temporaries_in(d / "s").empty());
    for (const auto& e : fs::directory_iterator(d / "s"))  // synth is deterministic: each as the whole series' step
        BOOST_TEST((read_all(e.path()) == read_all(d / "big" / e.path().filename())), e.path());
}

BOOST_AUTO_TEST_CASE(sighup_stops_a_run_as_sigterm_does_and_under_nohup_the_run_goes_on, *boost::unit_test::timeout(180)) {
    // A closed terminal or ssh session killed the run by the signal and left .NAME.mp4.tmp. Now:
    // 129 with the stop's last line, the frames written byte-equal to an unstopped run's, the
    // movie of the frames done finalised, no temporary; before the run, one line and 129; and
    // under nohup (SIGHUP ignored when tvvr starts) it stays ignored and the run ends whole.
    temp_dir d;
    synth(d, "in", "64", "f32", 8);  // 1 MB a step: 2 s a step at --io-bandwidth 0.5
    const std::string in = (d / "in").string();
    auto args = [&](const std::string& out, const std::string& mbps) {
        return std::vector<std::string>{"render", in, "-o", (d / out).string(), "-P", "2", "--image", "24x24", "--format", "png",
                                        "--io-bandwidth", mbps, "--movie", (d / out / "m.mp4").string()};
    };
    BOOST_TEST_REQUIRE(run_tvvr(args("ref", "0"), d / "err").status == 0);
    auto frames_are_the_references = [&](const std::string& out) {
        std::size_t n = 0;
        for (const auto& [name, bytes] : snapshot(d / out))
            if (name.rfind("frame_", 0) == 0) {
                ++n;
                BOOST_TEST((bytes == read_all(d / "ref" / name)), name);
            }
        return n;
    };
    const auto r = run_tvvr(args("o", "0.5"), d / "err", {},
                            signal_when([&](pid_t) { return fs::exists(d / "o/frame_0000.png"); }, std::chrono::milliseconds(0), SIGHUP),
                            std::chrono::seconds(60));
    BOOST_TEST_CONTEXT(r.err) {
        BOOST_TEST(r.signal == 0);  // it died of the signal
        BOOST_TEST(r.status == 129);
        const std::string last = r.err.substr(r.err.rfind('\n', r.err.size() - 2) + 1);
        BOOST_TEST(last.rfind("tvvr: stopped by signal 1", 0) == 0u);
        BOOST_TEST(temporaries_in(d / "o").empty());
        const std::size_t kept = frames_are_the_references("o");
        BOOST_TEST(kept >= 1u);
        BOOST_TEST(kept < 8u);  // stopped, not run to its end
        BOOST_TEST(fs::file_size(d / "o/m.mp4") > 100u);  // the movie of the frames done
    }
    // Before the first frame (the range scan of two steps without min/max in their headers, read at
    // 1 kB/s): one line, 129.
    fs::create_directory(d / "scan");
    const std::string head = "NRRD0004\ntype: uchar\ndimension: 3\nsizes: 128 128 128\nencoding: raw\n\n";
    for (const char* n : {"scan/a.nrrd", "scan/b.nrrd"}) d.write(n, head + std::string(128 * 128 * 128, '\x20'));
    const auto early = run_tvvr({"render", (d / "scan").string(), "-o", (d / "early").string(), "-P", "2", "--io-bandwidth", "0.001"}, d / "err", {},
                                signal_when([](pid_t pid) { return signal_bit(pid, "SigCgt:", SIGHUP); }, std::chrono::milliseconds(300), SIGHUP),
                                std::chrono::seconds(30));
    BOOST_TEST(early.signal == 0, early.err);
    BOOST_TEST(early.status == 129, early.err);
    BOOST_TEST(lines_of(early.err) == 1u, early.err);
    BOOST_TEST(early.err.rfind("tvvr: stopped by signal 1 (SIGHUP)", 0) == 0u, early.err);
    BOOST_TEST(!fs::exists(d / "early"));
    // nohup: ignored before exec, it stays ignored; the signal lands mid-run and changes nothing.
    const auto nohup = run_tvvr(args("n", "4"), d / "err", [] { signal(SIGHUP, SIG_IGN); },
                                signal_when([&](pid_t) { return fs::exists(d / "n/frame_0000.png"); }, std::chrono::milliseconds(0), SIGHUP),
                                std::chrono::seconds(60));
    BOOST_TEST(nohup.signal == 0, nohup.err);
    BOOST_TEST(nohup.status == 0, nohup.err);
    BOOST_TEST(frames_are_the_references("n") == 8u);
    BOOST_TEST(temporaries_in(d / "n").empty());
}

BOOST_AUTO_TEST_SUITE_END()
