// Memory flat in the series' length, through the real binary: the peak resident set (the
// kernel's VmHWM, in the summary CSV) stays under --memory-budget and does not grow with the
// number of steps; a budget below the run's least need is one line naming it; the min/max
// cache spares a second render its scan and is refused for a file that changed.
#include <boost/test/unit_test.hpp>

#include <fcntl.h>
#include <sys/stat.h>

#include <chrono>
#include <cstdint>
#include <fstream>
#include <map>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "support/files.hpp"
#include "support/sanitizers.hpp"
#include "support/spawn.hpp"
#include "support/temp_dir.hpp"
#include "app_helpers.hpp"

namespace fs = std::filesystem;
using tvvr::test::read_all;
using tvvr::test::temp_dir;
using tvvr::testing::run_program;
using tvvr::testing::tvvr_binary;
using namespace tvvr::test::app;

namespace {

boost::test_tools::assertion_result resident_memory_is_the_programs(boost::unit_test::test_unit_id) {
    return tvvr::test::not_under_shadow_sanitizer(
        "under ASan or TSan the shadow memory is resident too: the resident-set cases are skipped");
}

// `steps` NRRD steps of n^3 floats with no min/max in their headers (so the range is a scan),
// step s a ramp up to 1 + s; then waited until they are older than two ticks of the file
// system's clock, so the min/max cache may record them (pipeline/range_cache.hpp).
void write_series(const fs::path& dir, int n, int steps) {
    fs::create_directories(dir);
    const std::size_t count = static_cast<std::size_t>(n) * static_cast<std::size_t>(n) * static_cast<std::size_t>(n);
    std::vector<float> v(count);
    for (int s = 0; s < steps; ++s) {
        for (std::size_t i = 0; i < count; ++i)
            v[i] = static_cast<float>(1 + s) * static_cast<float>(i % 4096) / 4095.0f;
        char name[32];
        std::snprintf(name, sizeof name, "step_%03d.nrrd", s);
        std::ofstream f(dir / name, std::ios::binary);
        f << "NRRD0004\ntype: float\ndimension: 3\nsizes: " << n << " " << n << " " << n
          << "\nencoding: raw\nendian: little\n\n";
        f.write(reinterpret_cast<const char*>(v.data()), static_cast<std::streamsize>(count * sizeof(float)));
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(60));
}

struct run_out {
    int status = -1;
    std::string out, err;
    std::map<std::string, std::string> summary;  // the last --summary row, by column
};

// tvvr render IN -P 2 --image 64x64 --summary FILE EXTRA, with --no-output unless EXTRA names
// an output; not -q: the summary lines (stdout) are part of what is checked.
run_out render(const temp_dir& d, const fs::path& in, std::vector<std::string> extra) {
    const fs::path csv = d / "summary.csv";
    fs::remove(csv);
    std::vector<std::string> args{"render", in.string(), "-P", "2", "--image", "64x64", "--summary", csv.string()};
    if (std::find(extra.begin(), extra.end(), "-o") == extra.end()) args.push_back("--no-output");
    args.insert(args.end(), extra.begin(), extra.end());
    const fs::path cache = d / "cache";
    const auto r = run_program(tvvr_binary().string(), args, d / "err", d / "out",
                               [cache] { setenv("XDG_CACHE_HOME", cache.c_str(), 1); });
    run_out o{r.status, r.out, r.err, {}};
    if (r.status == 0 && fs::exists(csv)) {
        std::ifstream f(csv);
        std::string header, row, line;
        std::getline(f, header);
        while (std::getline(f, line))
            if (!line.empty()) row = line;
        std::stringstream h(header), v(row);
        for (std::string name, value; std::getline(h, name, ',') && std::getline(v, value, ',');) o.summary[name] = value;
    }
    return o;
}

std::uint64_t number(const run_out& r, const std::string& column) {
    BOOST_TEST_REQUIRE(r.summary.count(column) == 1u, column << " not in the summary");
    return std::stoull(r.summary.at(column));
}

}  // namespace

BOOST_AUTO_TEST_SUITE(memory_budget)

BOOST_AUTO_TEST_CASE(a_budget_below_the_runs_least_need_is_one_line_naming_it_and_that_need_holds_the_run,
                     *boost::unit_test::precondition(resident_memory_is_the_programs)) {
    temp_dir d;
    write_series(d / "in", 48, 6);
    const auto refused = render(d, d / "in", {"--memory-budget", "1M"});
    BOOST_TEST(refused.status == 1);
    BOOST_TEST(lines_of(refused.err) == 1u, refused.err);
    const std::string head = "tvvr: --memory-budget 1048576: below what the run needs at least, ";
    BOOST_TEST_REQUIRE(refused.err.rfind(head, 0) == 0u, refused.err);
    const std::uint64_t least = std::stoull(refused.err.substr(head.size()));
    BOOST_TEST(least > (1u << 20));
    // A budget of that need (and 4 MiB for what the process may hold more at its plan than this
    // one did): the run completes and its peak resident set is under it.
    const std::uint64_t budget = least + (4u << 20);
    const auto ok = render(d, d / "in", {"--memory-budget", std::to_string(budget)});
    BOOST_TEST_REQUIRE(ok.status == 0, ok.err);
    BOOST_TEST(number(ok, "memory_budget_bytes") == budget);
    BOOST_TEST(number(ok, "peak_rss_bytes") > 0u);
    BOOST_TEST(number(ok, "peak_rss_bytes") <= budget, number(ok, "peak_rss_bytes") << " bytes resident, budget " << budget);
    BOOST_TEST(ok.out.find("memory: peak resident ") != std::string::npos, ok.out);
    // Bad sizes are usage errors.
    for (const std::string bad : {"12X", "0", "-1G", "G", "1e400"}) {
        const auto u = render(d, d / "in", {"--memory-budget", bad});
        BOOST_TEST(u.status == 2, bad);
        BOOST_TEST(u.err.find("tvvr: --memory-budget " + bad + ": expected a size such as 512M or 2G") == 0u, u.err);
    }
}

BOOST_AUTO_TEST_CASE(read_ahead_shrinks_first_and_the_resident_set_stays_under_the_budget,
                     *boost::unit_test::precondition(resident_memory_is_the_programs)) {
    temp_dir d;
    write_series(d / "in", 64, 12);  // 1 MiB a step
    const auto wide = render(d, d / "in", {"--readahead", "8", "--memory-budget", "8G"});
    BOOST_TEST_REQUIRE(wide.status == 0, wide.err);
    BOOST_TEST(number(wide, "K") == 8u);
    // The least need at K = 0, from the refusal, plus two steps: K comes down to about 2.
    const auto refused = render(d, d / "in", {"--readahead", "8", "--memory-budget", "1M"});
    const std::string head = "tvvr: --memory-budget 1048576: below what the run needs at least, ";
    BOOST_TEST_REQUIRE(refused.err.rfind(head, 0) == 0u, refused.err);
    // 6.5 MiB above it: K comes down (each step of K is 1 MiB), to 6 or less.
    const std::uint64_t budget = std::stoull(refused.err.substr(head.size())) + (13u << 19);
    const auto fit = render(d, d / "in", {"--readahead", "8", "--memory-budget", std::to_string(budget)});
    BOOST_TEST_REQUIRE(fit.status == 0, fit.err);
    BOOST_TEST(number(fit, "K") < 8u);
    BOOST_TEST(number(fit, "peak_rss_bytes") <= budget, number(fit, "peak_rss_bytes") << " bytes resident, budget " << budget);
    BOOST_TEST(fit.out.find("--readahead 8 lowered to " + std::to_string(number(fit, "K")) + " to fit it") != std::string::npos,
               fit.out);
}

BOOST_AUTO_TEST_CASE(where_k_0_does_not_fit_each_node_works_on_one_frame_with_read_ahead_again_and_the_same_frames,
                     *boost::unit_test::precondition(resident_memory_is_the_programs)) {
    temp_dir d;
    write_series(d / "in", 128, 5);  // 8 MiB a step; a node's half in voxel words 8.5 MiB a frame
    // Two frames a node at K = 0: what the plan counts (the summary's "planned at most", in MB).
    const auto two = render(d, d / "in", {"--readahead", "0", "--memory-budget", "8G", "-o", (d / "two").string()});
    BOOST_TEST_REQUIRE(two.status == 0, two.err);
    const std::string planned = "planned at most ";
    const auto at = two.out.find(planned);
    BOOST_TEST_REQUIRE(at != std::string::npos, two.out);
    const auto two_at_k0 = static_cast<std::uint64_t>(std::stod(two.out.substr(at + planned.size())) * 1e6);
    // 2 MB under it: K = 0 does not fit two frames a node, but one frame a node fits with K = 1
    // (one 8 MiB step more, 17 MiB of bricks less), and it renders the same frames.
    const std::uint64_t budget = two_at_k0 - 2'000'000;
    const auto one = render(d, d / "in", {"--memory-budget", std::to_string(budget), "-o", (d / "one").string()});
    BOOST_TEST_REQUIRE(one.status == 0, one.err);
    BOOST_TEST(one.out.find("each node works on one frame at a time (not two) to fit it") != std::string::npos, one.out);
    BOOST_TEST(number(one, "K") == 1u);
    BOOST_TEST(number(one, "peak_rss_bytes") <= budget, number(one, "peak_rss_bytes") << " bytes resident, budget " << budget);
    const auto a = tvvr::test::snapshot(d / "two"), b = tvvr::test::snapshot(d / "one");
    BOOST_TEST((a.size() == 6u && a.count("frame_0004.png") == 1u));  // five frames and tvvr_run.json
    BOOST_TEST((a == b));
    // Below one frame a node at K = 0 the run is refused, and the line says so.
    const auto refused = render(d, d / "in", {"--memory-budget", "1M"});
    BOOST_TEST(refused.status == 1);
    BOOST_TEST(refused.err.find("--readahead 0, one frame at a time a node,") != std::string::npos, refused.err);
}

BOOST_AUTO_TEST_CASE(with_a_movie_its_encoder_counts_and_the_resident_set_stays_under_the_least_budget,
                     *boost::unit_test::precondition(resident_memory_is_the_programs)) {
    temp_dir d;
    write_series(d / "in", 32, 8);
    auto args = [&](const std::string& budget) {
        return std::vector<std::string>{"-o", (d / "frames").string(), "--format", "none", "--movie", (d / "frames" / "m.mp4").string(),
                                        "--memory-budget", budget, "--overwrite"};
    };
    const auto refused = render(d, d / "in", args("1M"));
    const std::string head = "tvvr: --memory-budget 1048576: below what the run needs at least, ";
    BOOST_TEST_REQUIRE(refused.err.rfind(head, 0) == 0u, refused.err);
    BOOST_TEST(refused.err.find("movie 51380224,") != std::string::npos, refused.err);  // 256 x 64 x 64 + 48 MiB
    const std::uint64_t budget = std::stoull(refused.err.substr(head.size())) + (4u << 20);
    const auto ok = render(d, d / "in", args(std::to_string(budget)));
    BOOST_TEST_REQUIRE(ok.status == 0, ok.err);
    BOOST_TEST(fs::file_size(d / "frames" / "m.mp4") > 0u);
    BOOST_TEST(number(ok, "peak_rss_bytes") <= budget, number(ok, "peak_rss_bytes") << " bytes resident, budget " << budget);
}

BOOST_AUTO_TEST_CASE(the_peak_resident_set_does_not_grow_with_the_series_length,
                     *boost::unit_test::precondition(resident_memory_is_the_programs)) {
    temp_dir d;
    write_series(d / "short", 64, 4);  // 1 MiB a step
    write_series(d / "long", 64, 28);
    std::uint64_t peak_short = 0, peak_long = 0;
    for (int i = 0; i < 2; ++i) {  // the smaller of two runs each: a run's peak, not a neighbour's noise
        fs::remove_all(d / "cache");  // a scan every time: the case is the scan's memory
        const auto s = render(d, d / "short", {});
        fs::remove_all(d / "cache");
        const auto l = render(d, d / "long", {});
        BOOST_TEST_REQUIRE(s.status == 0, s.err);
        BOOST_TEST_REQUIRE(l.status == 0, l.err);
        BOOST_TEST(l.out.find("a scan of all 28 steps") != std::string::npos, l.out);
        peak_short = i == 0 ? number(s, "peak_rss_bytes") : std::min(peak_short, number(s, "peak_rss_bytes"));
        peak_long = i == 0 ? number(l, "peak_rss_bytes") : std::min(peak_long, number(l, "peak_rss_bytes"));
    }
    // Keeping every step, the long series held 24 MiB more; streaming, at most what a few
    // more frames' bookkeeping and metrics rows take.
    BOOST_TEST(peak_long <= peak_short + (6u << 20), "28 steps: " << peak_long << " bytes, 4 steps: " << peak_short);
}

BOOST_AUTO_TEST_CASE(a_second_render_scans_nothing_and_a_touched_or_rewritten_step_is_scanned_again) {
    temp_dir d;
    write_series(d / "in", 16, 5);
    const auto first = render(d, d / "in", {});
    BOOST_TEST_REQUIRE(first.status == 0, first.err);
    BOOST_TEST(first.out.find("range 0 .. 5 (from a scan of all 5 steps, in the start-up latency") != std::string::npos, first.out);
    const auto second = render(d, d / "in", {});
    BOOST_TEST_REQUIRE(second.status == 0, second.err);
    BOOST_TEST(second.out.find("range 0 .. 5 (from a scan of all 5 steps, every one from the min/max cache: nothing read)") !=
                   std::string::npos,
               second.out);
    // Touched: scanned again.
    const fs::path step2 = d / "in" / "step_002.nrrd";
    const timespec now[2] = {{0, UTIME_NOW}, {0, UTIME_NOW}};
    BOOST_TEST_REQUIRE(::utimensat(AT_FDCWD, step2.c_str(), now, 0) == 0);
    std::this_thread::sleep_for(std::chrono::milliseconds(60));  // past the clock ticks a rewrite could hide in
    const auto touched = render(d, d / "in", {});
    BOOST_TEST(touched.out.find("a scan of all 5 steps (4 from the min/max cache)") != std::string::npos, touched.out);
    // Rewritten with the same size (steps 0..3 of a series whose step 4 reaches 50): the new
    // range, not the cached one.
    {
        std::vector<float> v(16 * 16 * 16, 50.0f);
        std::string text = read_all(d / "in" / "step_004.nrrd");
        const std::size_t data = text.size() - v.size() * sizeof(float);
        std::ofstream f(d / "in" / "step_004.nrrd", std::ios::binary | std::ios::in | std::ios::out);
        f.seekp(static_cast<std::streamoff>(data));
        f.write(reinterpret_cast<const char*>(v.data()), static_cast<std::streamsize>(v.size() * sizeof(float)));
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(60));
    const auto rewritten = render(d, d / "in", {});
    BOOST_TEST(rewritten.out.find("range 0 .. 50 (from a scan of all 5 steps (4 from the min/max cache)") != std::string::npos,
               rewritten.out);
}

BOOST_AUTO_TEST_SUITE_END()
