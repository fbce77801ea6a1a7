// A node that fails mid-run stops the run with its error; frames already written stay intact.
#include <boost/test/unit_test.hpp>

#include "common/error.hpp"
#include "fixture.hpp"
#include "output/frame.hpp"
#include "runtime/machine.hpp"

using namespace tvvr;
using namespace tvvr::testing;
namespace utf = boost::unit_test;

BOOST_AUTO_TEST_SUITE(faults)

BOOST_AUTO_TEST_CASE(a_node_failing_mid_run_stops_it_with_its_error_and_keeps_written_frames, *utf::timeout(120)) {
    temp_dir dir;
    write_synth_series(dir.path / "in", {16, 16, 16}, scalar_type::f32, 12);
    const series s = open_series({(dir.path / "in").string()});
    for (auto [p, l] : {std::pair{1, 1}, {2, 2}, {4, 2}}) {
        const auto out = dir.path / ("out" + std::to_string(p) + std::to_string(l));
        auto o = small_options(p, l);
        o.write_frames = true;
        o.out_dir = out;
        o.inject_failure_at = 7;
        int appeared = 0;
        o.on_frame = [&](int done, int) { appeared = done; };
        BOOST_TEST_CONTEXT("P=" << p << " L=" << l) {
            try {
                pipeline::animate(s, o);
                BOOST_FAIL("the run did not fail");
            } catch (const runtime::run_error& e) {
                BOOST_TEST(std::string(e.what()).find("injected failure at step 7") != std::string::npos, e.what());
                BOOST_TEST(e.node() >= 0);
            }
            int files = 0;
            for (const auto& entry : std::filesystem::directory_iterator(out)) {
                const auto name = entry.path().filename().string();
                BOOST_TEST(name.find(".tmp") == std::string::npos, "left behind: " << name);
                BOOST_TEST(output::is_valid_frame(entry.path()), name);
                ++files;
            }
            BOOST_TEST(files == appeared);  // every frame reported as appeared is there, and only those
            BOOST_TEST(!std::filesystem::exists(out / output::frame_name(7, output::format::exr)));
        }
    }
}

BOOST_AUTO_TEST_CASE(bad_run_options_are_errors_before_anything_runs) {
    temp_dir dir;
    write_synth_series(dir.path / "in", {8, 8, 8}, scalar_type::u8, 2);
    const series s = open_series({(dir.path / "in").string()});
    auto message = [&](pipeline::options o) -> std::string {
        try {
            pipeline::animate(s, o);
        } catch (const tvvr::error& e) {
            return e.what();
        }
        return "";
    };
    auto o = small_options(4, 3);
    BOOST_TEST(message(o) == "-L 3: the number of partitions must divide P = 4; valid values: 1, 2, 4");
    o = small_options(2, 1);
    o.dist = pipeline::distribution::direct;
    BOOST_TEST(message(o).find("needs a bricked store") != std::string::npos);
    o = small_options(3, 1);
    o.compositor = composite::strategy::binary_swap;
    BOOST_TEST(message(o).find("power of two") != std::string::npos);
    o = small_options(1, 1);
    o.write_frames = true;
    o.out_dir = "/proc/tvvr-cannot-be-here";
    BOOST_TEST(message(o).find("/proc/tvvr-cannot-be-here") == 0u);
}

BOOST_AUTO_TEST_SUITE_END()
