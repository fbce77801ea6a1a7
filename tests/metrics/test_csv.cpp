// The frames CSV round-trips exactly; the summary CSV writes its header once and refuses
// a file whose header differs.
#include <boost/test/unit_test.hpp>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <limits>
#include <unistd.h>

#include "common/error.hpp"
#include "metrics/csv.hpp"

using namespace tvvr::metrics;
namespace fs = std::filesystem;

namespace {

// A fresh directory per test, removed afterwards.
struct scratch {
    fs::path dir = fs::temp_directory_path() /
                   ("tvvr-metrics-" + std::to_string(::getpid()) + "-" +
                    boost::unit_test::framework::current_test_case().p_name.get());
    scratch() { fs::create_directories(dir); }
    ~scratch() { fs::remove_all(dir); }
};

frame_record sample(int step, double t0) {
    frame_record f{step, step % 3, t0, t0 + 0.1, t0 + 0.2 / 3.0, t0 + 1e-9, t0 + 1.0 / 7.0, t0 + 2.5,
                   t0 + 2.75, t0 + 3.0};
    f.frame = 2 * step + 1;  // a timeline of more frames than steps
    f.weight = step == 3 ? 1.0f / 3.0f : 0.0f;
    // Decoded (a compressed store) between distributed and init; step 2 decoded nothing.
    f.decode_end = step == 2 ? std::numeric_limits<double>::quiet_NaN() : t0 + 0.2 / 3.0 + 1e-10;
    return f;
}

}  // namespace

BOOST_AUTO_TEST_CASE(frames_csv_round_trips_every_time_bit_for_bit) {
    scratch s;
    run_log log;
    for (int i = 4; i >= 0; --i) log.frames.push_back(sample(i, 0.3 * i));
    for (auto& f : log.frames) f.time = f.step == 2 ? std::numeric_limits<double>::quiet_NaN() : 0.1 * f.step;  // step 2: none
    for (auto& f : log.frames) f.clipped = 7.0 * f.step;
    for (int i = 0; i < 5; ++i) log.cameras.push_back({2 * i + 1, 35 + i / 3.0, -12.5, 1.0 / 3.0, 30, 7, 1.25, {0.1, 64, -3}});
    write_frames_csv(s.dir / "m.csv", log);
    for (const auto& e : fs::directory_iterator(s.dir))  // no temporary (".m.csv.XXXXXX.tmp") left
        BOOST_TEST(e.path().filename().string().find(".tmp") == std::string::npos, e.path());
    const auto back = read_frames_csv(s.dir / "m.csv");
    BOOST_TEST(back.frames_written);
    BOOST_REQUIRE(back.frames.size() == 5u);
    for (int i = 0; i < 5; ++i) {  // written sorted by step
        const auto& a = back.frames[static_cast<std::size_t>(i)];
        const auto b = sample(i, 0.3 * i);
        BOOST_TEST(a.step == b.step);
        BOOST_TEST(a.group == b.group);
        BOOST_TEST(a.read_start == b.read_start);
        BOOST_TEST(a.distributed == b.distributed);
        BOOST_TEST(a.init_end == b.init_end);
        BOOST_TEST(a.raycast_end == b.raycast_end);
        BOOST_TEST(a.written == b.written);
        if (i == 2) BOOST_TEST(std::isnan(a.time));  // the physical time, when the files give one
        else BOOST_TEST(a.time == 0.1 * i);
        BOOST_TEST(a.clipped == 7.0 * i);
        BOOST_TEST(a.frame == b.frame);
        BOOST_TEST(a.weight == b.weight);
        if (i == 2) BOOST_TEST(std::isnan(a.decode_end));
        else BOOST_TEST(a.decode_end == b.decode_end);
    }
    BOOST_TEST(derive(back).overall_s == derive(log).overall_s);
    // And the camera of every frame, bit for bit.
    BOOST_REQUIRE(back.cameras.size() == 5u);
    for (int i = 0; i < 5; ++i) {
        const auto& c = back.cameras[static_cast<std::size_t>(i)];
        BOOST_TEST(c.frame == 2 * i + 1);
        BOOST_TEST(c.azimuth_deg == 35 + i / 3.0);
        BOOST_TEST(c.distance == 1.0 / 3.0);
        BOOST_TEST(c.zoom == 1.25);
        BOOST_TEST(c.focus[2] == -3.0);
    }
}

BOOST_AUTO_TEST_CASE(frames_csv_without_written_times_reads_back_as_no_output) {
    scratch s;
    run_log log;
    log.frames_written = false;
    log.frames = {sample(0, 0.0)};
    log.frames[0].written = std::numeric_limits<double>::quiet_NaN();
    write_frames_csv(s.dir / "m.csv", log);
    const auto back = read_frames_csv(s.dir / "m.csv");
    BOOST_TEST(!back.frames_written);
    BOOST_TEST(std::isnan(back.frames[0].written));
    BOOST_TEST(derive(back).overall_s == 2.75);
}

BOOST_AUTO_TEST_CASE(the_l_column_reads_back_and_a_file_without_it_reads_as_unknown) {
    scratch s;
    run_log log;
    log.frames = {sample(0, 0.0), sample(1, 1.0)};
    log.frames[0].partitions = 2;
    log.frames[1].partitions = 4;  // the run moved from L = 2 to L = 4 after step 0
    write_frames_csv(s.dir / "m.csv", log);
    const auto back = read_frames_csv(s.dir / "m.csv");
    BOOST_TEST(back.frames[0].partitions == 2);
    BOOST_TEST(back.frames[1].partitions == 4);
    {
        std::ofstream out(s.dir / "old.csv");
        out << "step,group,read_start_s,read_end_s,distributed_s,init_end_s,raycast_end_s,"
               "composite_end_s,assembled_s,written_s,appears_s\n"
            << "0,0,0.1,0.2,0.3,,,,0.5,0.6,0.6\n";
    }
    const auto old = read_frames_csv(s.dir / "old.csv");
    BOOST_TEST(old.frames[0].partitions == 0);
    BOOST_TEST(old.frames[0].read_end == 0.2);
    BOOST_TEST(old.frames[0].written == 0.6);
}

BOOST_AUTO_TEST_CASE(a_malformed_frames_csv_names_the_file_line_and_column) {
    scratch s;
    {
        std::ofstream out(s.dir / "bad.csv");
        out << "step,group,read_start_s,read_end_s,distributed_s,init_end_s,raycast_end_s,"
               "composite_end_s,assembled_s,written_s,appears_s\n"
            << "0,0,0.1,x,,,,,,,\n";
    }
    try {
        read_frames_csv(s.dir / "bad.csv");
        BOOST_FAIL("expected an error");
    } catch (const tvvr::error& e) {
        const std::string m = e.what();
        BOOST_TEST(m.find("bad.csv:2") != std::string::npos);
        BOOST_TEST(m.find("read_end_s") != std::string::npos);
    }
}

BOOST_AUTO_TEST_CASE(summary_csv_writes_the_header_once_and_one_row_per_run) {
    scratch s;
    derived d;
    d.frames = 4;
    d.startup_latency_s = 1.5;
    d.overall_s = 6.0;
    append_summary_csv(s.dir / "s.csv", {{"P", "4"}, {"L", "2"}, {"dataset", "a,b"}}, d);
    d.overall_s = 7.0;
    append_summary_csv(s.dir / "s.csv", {{"P", "4"}, {"L", "4"}, {"dataset", "a,b"}}, d);
    const auto lines = csv::read_lines(s.dir / "s.csv");
    BOOST_REQUIRE(lines.size() == 3u);
    const auto header = csv::split(lines[0]);
    BOOST_TEST(header[0] == "P");
    BOOST_TEST(header[3] == "frames");
    BOOST_TEST(header[5] == "overall_s");
    const auto row = csv::split(lines[2]);
    BOOST_TEST(row[1] == "4");
    BOOST_TEST(row[2] == "a,b");  // quoted on write, unquoted on read
    BOOST_TEST(row[5] == "7");
}

BOOST_AUTO_TEST_CASE(appending_to_a_summary_with_another_header_is_an_error) {
    scratch s;
    append_summary_csv(s.dir / "s.csv", {{"P", "4"}, {"L", "2"}}, derived{});
    try {
        append_summary_csv(s.dir / "s.csv", {{"P", "4"}, {"K", "1"}}, derived{});
        BOOST_FAIL("expected an error");
    } catch (const tvvr::error& e) {
        const std::string m = e.what();
        BOOST_TEST(m.find("column 2") != std::string::npos);
        BOOST_TEST(m.find("'L'") != std::string::npos);
    }
    BOOST_TEST(csv::read_lines(s.dir / "s.csv").size() == 2u);
}
