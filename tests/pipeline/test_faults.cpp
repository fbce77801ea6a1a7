// A node that fails mid-run stops the run with its error; frames already written stay intact.
#include <boost/test/unit_test.hpp>

#include <chrono>
#include <cstring>

#include "common/error.hpp"
#include "fixture.hpp"
#include "output/frame.hpp"
#include "runtime/machine.hpp"
#include "support/forked_child.hpp"

using namespace tvvr;
using namespace tvvr::testing;
namespace utf = boost::unit_test;

BOOST_AUTO_TEST_SUITE(faults)

BOOST_AUTO_TEST_CASE(a_node_failing_mid_run_stops_it_with_its_error_and_keeps_written_frames, *utf::timeout(120)) {
    temp_dir dir;
    write_synth_series(dir.path() / "in", {16, 16, 16}, scalar_type::f32, 12);
    const series s = open_series({(dir.path() / "in").string()});
    for (auto [p, l] : {std::pair{1, 1}, {2, 2}, {4, 2}}) {
        const auto out = dir.path() / ("out" + std::to_string(p) + std::to_string(l));
        auto o = small_options(p, l);
        o.output.write_frames = true;
        o.output.out_dir = out;
        pipeline::run_hooks hooks;
        hooks.inject_failure_at = 7;
        int appeared = 0;
        const pipeline::progress_fn count = [&](int done, int) { appeared = done; };
        BOOST_TEST_CONTEXT("P=" << p << " L=" << l) {
            try {
                pipeline::animate(s, o, count, hooks);
                BOOST_FAIL("the run did not fail");
            } catch (const runtime::run_error& e) {
                BOOST_TEST(std::string(e.what()).find("injected failure at frame 7") != std::string::npos, e.what());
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

// A node's peer router that dies of its own error (bad_alloc when its first message arrives,
// through run_hooks::router_fails_on) stops the run with that error, for every node of a group
// of 4. Before session 11 the router closed its node's slots and window only on the stop, so the
// node's frame tasks waited for ever for pieces no one would route, its loop for a permit, and
// the run hung (found with one allocation failing once, in a sweep of the real binary). Each run
// is a child process, given 30 s: a hang is a failure here, not the suite's timeout.
BOOST_AUTO_TEST_CASE(a_peer_router_that_fails_stops_the_run_with_its_error_never_a_hang, *utf::timeout(300)) {
    temp_dir dir;
    write_synth_series(dir.path() / "in", {16, 16, 16}, scalar_type::f32, 6);
    const series s = open_series({(dir.path() / "in").string()});
    for (int node = 0; node < 4; ++node)
        for (int repeat = 0; repeat < 3; ++repeat) {
            const auto r = test::in_forked_child(
                [&] {
                    try {
                        pipeline::run_hooks hooks;
                        hooks.router_fails_on = node;
                        pipeline::animate(s, small_options(4, 1), {}, hooks);
                    } catch (const runtime::run_error& e) {
                        return e.node() == node && std::strstr(e.what(), "not enough memory") ? 0 : 3;
                    } catch (...) {
                        return 4;
                    }
                    return 5;  // completed: the router's failure was lost
                },
                std::chrono::seconds(30));
            BOOST_TEST_CONTEXT("the router of node " << node << " fails, run " << repeat) {
                BOOST_TEST(!r.hung);
                BOOST_TEST(r.status == 0, "0: run_error of the node, naming the memory; 3: another error; 4: another "
                                          "exception; 5: completed; -1: signal " << r.signal);
            }
        }
}

BOOST_AUTO_TEST_CASE(bad_run_options_are_errors_before_anything_runs) {
    temp_dir dir;
    write_synth_series(dir.path() / "in", {8, 8, 8}, scalar_type::u8, 2);
    const series s = open_series({(dir.path() / "in").string()});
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
    o.flow.dist = pipeline::distribution::direct;
    BOOST_TEST(message(o).find("needs a bricked store") != std::string::npos);
    o = small_options(3, 1);
    o.flow.compositor = composite::strategy::binary_swap;
    BOOST_TEST(message(o).find("power of two") != std::string::npos);
    o = small_options(1, 1);
    o.output.write_frames = true;
    o.output.out_dir = "/proc/tvvr-cannot-be-here";
    BOOST_TEST(message(o).find("/proc/tvvr-cannot-be-here") == 0u);
}

BOOST_AUTO_TEST_SUITE_END()

BOOST_AUTO_TEST_SUITE(vanishing_steps)

namespace {
struct four_step_series {
    temp_dir dir;
    series s;
    four_step_series() {
        write_synth_series(dir.path() / "in", {16, 16, 16}, scalar_type::f32, 6);
        s = open_series({(dir.path() / "in").string()});  // opened while every step was whole
    }
    void truncate_step(int i) { std::filesystem::resize_file(s.steps[static_cast<std::size_t>(i)].data, 200); }
    void remove_step(int i) { std::filesystem::remove(s.steps[static_cast<std::size_t>(i)].data); }
};
}  // namespace

BOOST_AUTO_TEST_CASE(a_step_truncated_after_the_start_stops_the_run_naming_the_file, *utf::timeout(60)) {
    four_step_series data;
    data.truncate_step(3);
    auto o = small_options(2, 2);
    o.output.write_frames = true;
    o.output.out_dir = data.dir.path() / "out";
    const pipeline::result r = pipeline::run_animation(pipeline::make_plan(data.s, o));
    BOOST_REQUIRE(r.error);
    try {
        std::rethrow_exception(r.error);
    } catch (const runtime::run_error& e) {
        BOOST_TEST(std::string(e.what()).find(data.s.steps[3].data.filename().string()) != std::string::npos, e.what());
    }
    // The log holds exactly the frames whose files are there, and each of them is valid.
    int files = 0;
    for (const auto& entry : std::filesystem::directory_iterator(o.output.out_dir)) {
        BOOST_TEST(output::is_valid_frame(entry.path()), entry.path());
        ++files;
    }
    BOOST_TEST(files == static_cast<int>(r.log.frames.size()));
    for (const auto& f : r.log.frames)
        BOOST_TEST(std::filesystem::exists(o.output.out_dir / output::frame_name(f.step, output::format::exr)));
    BOOST_TEST(!std::filesystem::exists(o.output.out_dir / output::frame_name(3, output::format::exr)));
}

BOOST_AUTO_TEST_CASE(with_skip_a_truncated_and_a_vanished_step_are_skipped_and_the_rest_rendered, *utf::timeout(60)) {
    four_step_series data;
    data.truncate_step(1);
    data.remove_step(4);
    for (auto [p, l] : {std::pair{1, 1}, {2, 2}, {4, 2}}) {
        auto o = small_options(p, l);
        o.io.skip_unreadable_steps = true;
        const captured c = run_capturing(data.s, o);
        BOOST_TEST_CONTEXT("P=" << p << " L=" << l) {
            BOOST_TEST(!c.result.error);
            BOOST_REQUIRE(c.result.skipped.size() == 2u);
            BOOST_TEST(c.result.skipped[0].first == 1);
            BOOST_TEST(c.result.skipped[1].first == 4);
            BOOST_TEST(c.result.skipped[1].second.find(data.s.steps[4].data.filename().string()) != std::string::npos);
            BOOST_TEST(c.frames.size() == 4u);
            for (int step : {0, 2, 3, 5}) {
                BOOST_REQUIRE(c.frames.count(step));
                BOOST_TEST(max_difference(c.frames.at(step), reference_frame(data.s, step, o)) <= 1e-5f);
            }
        }
    }
}

BOOST_AUTO_TEST_SUITE_END()
