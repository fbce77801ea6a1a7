// What a user sees when a run is interrupted or the disk fills: the real binary, real signals.
#include <boost/test/unit_test.hpp>

#include <sys/mount.h>

#include <cerrno>
#include <cstring>

#include "fixture.hpp"
#include "output/frame.hpp"
#include "support/spawn.hpp"

using namespace tvvr;
using namespace tvvr::testing;
namespace utf = boost::unit_test;

namespace {

int frame_files(const std::filesystem::path& dir, bool& all_valid) {
    int n = 0;
    all_valid = true;
    if (!std::filesystem::exists(dir)) return 0;
    for (const auto& e : std::filesystem::directory_iterator(dir)) {
        if (e.path().filename() == "tvvr_run.json") continue;  // the run's manifest, written before the first frame
        ++n;
        all_valid = all_valid && output::is_valid_frame(e.path());
    }
    return n;
}

}  // namespace

BOOST_AUTO_TEST_SUITE(cli_faults)

BOOST_AUTO_TEST_CASE(sigint_and_sigterm_keep_the_frames_written_and_exit_130_or_143, *utf::timeout(120)) {
    temp_dir dir;
    write_synth_series(dir.path() / "in", {32, 32, 32}, scalar_type::f32, 40);
    for (int sig : {SIGINT, SIGTERM}) {
        const auto out = dir.path() / ("out" + std::to_string(sig));
        const auto csv = dir.path() / ("m" + std::to_string(sig) + ".csv");
        // A slow disk (1 MB/s: 0.13 s a step) so the run is still going when the signal comes.
        const child_result r = run_tvvr(
            {"render", (dir.path() / "in").string(), "-o", out.string(), "--io-bandwidth", "1", "--metrics", csv.string(), "-q",
             "--format", "exr"},
            dir.path() / "err.txt", {}, [&](pid_t pid) {
                const auto first = out / output::frame_name(1, output::format::exr);
                const auto give_up = std::chrono::steady_clock::now() + std::chrono::seconds(30);
                while (!std::filesystem::exists(first) && std::chrono::steady_clock::now() < give_up)
                    std::this_thread::sleep_for(std::chrono::milliseconds(5));
                kill(pid, sig);
            });
        BOOST_TEST_CONTEXT("signal " << sig << ", stderr: " << r.err) {
            BOOST_TEST(!r.timed_out);
            BOOST_TEST(r.status == 128 + sig);
            bool valid = false;
            const int files = frame_files(out, valid);
            BOOST_TEST(valid);
            BOOST_TEST(files >= 2);
            BOOST_TEST(files < 40);
            BOOST_TEST(count_lines(csv) == files + 1);  // header + exactly the frames written
        }
    }
}

BOOST_AUTO_TEST_CASE(a_full_disk_is_a_clear_error_and_leaves_no_partial_frame, *utf::timeout(120)) {
    temp_dir dir;
    write_synth_series(dir.path() / "in", {24, 24, 24}, scalar_type::f32, 40);
    const auto out = dir.path() / "out";
    std::filesystem::create_directories(out);
    // A real full disk: a 200 kB tmpfs (tests run as root, as CI does). Where mounting is not
    // allowed, a file-size limit below one frame makes the first write fail like a full disk.
    const bool mounted = mount("tmpfs", out.c_str(), "tmpfs", 0, "size=200k") == 0;
    std::function<void()> limit;
    if (!mounted) {
        BOOST_TEST_MESSAGE("cannot mount a tmpfs here (" << std::strerror(errno) << "): using RLIMIT_FSIZE");
        limit = [] {
            signal(SIGXFSZ, SIG_IGN);
            rlimit lim{20000, 20000};
            setrlimit(RLIMIT_FSIZE, &lim);
        };
    }
    const child_result r =
        run_tvvr({"render", (dir.path() / "in").string(), "-o", out.string(), "-q", "--image", "160x160"}, dir.path() / "err.txt", limit);
    bool valid = false;
    const int files = frame_files(out, valid);
    if (mounted) umount(out.c_str());
    BOOST_TEST_CONTEXT("stderr: " << r.err) {
        BOOST_TEST(!r.timed_out);
        BOOST_TEST(r.signal == 0);
        BOOST_TEST(r.status == 1);
        BOOST_TEST(std::count(r.err.begin(), r.err.end(), '\n') == 1);
        BOOST_TEST(r.err.find("frame_") != std::string::npos);
        BOOST_TEST(valid);  // no partial frame: every file there reads back
        if (mounted) BOOST_TEST(files >= 1);
        BOOST_TEST(files < 40);
    }
}

BOOST_AUTO_TEST_SUITE_END()
