// make_plan: the one place that checks a run's options and derives its sizes. Every message
// names the option; every derived size is the hand-computed number.
#include <boost/test/unit_test.hpp>

#include <string>

#include "common/error.hpp"
#include "fixture.hpp"
#include "io/backend.hpp"
#include "model/choose.hpp"
#include "pipeline/plan.hpp"

using namespace tvvr;
using namespace tvvr::testing;
namespace utf = boost::unit_test;

namespace {

std::string message_of(const series& s, const pipeline::options& o) {
    try {
        (void)pipeline::make_plan(s, o);
    } catch (const tvvr::error& e) {
        return e.what();
    }
    return "";
}

// Every value of the table has one text and parses back to itself.
template <class E, std::size_t N>
void check_round_trip(const enum_name<E> (&table)[N]) {
    for (const auto& n : table) {
        BOOST_TEST(name_in(table, n.value) == n.text);
        BOOST_TEST((value_in(table, n.text) == n.value));
    }
    BOOST_TEST(!value_in(table, "no-such-name").has_value());
}

struct small_series {
    temp_dir dir;
    series s;
    small_series() {
        write_synth_series(dir.path() / "in", {12, 10, 8}, scalar_type::f32, 5);
        s = open_series({(dir.path() / "in").string()});
    }
};

}  // namespace

BOOST_AUTO_TEST_SUITE(plan)

BOOST_AUTO_TEST_CASE(an_l_that_does_not_divide_p_is_an_error_listing_the_valid_values) {
    auto msg = [](int p, int l) -> std::string {
        try {
            (void)pipeline::check_partition(p, l);
        } catch (const tvvr::error& e) {
            return e.what();
        }
        return "";
    };
    BOOST_TEST(msg(12, 5) == "-L 5: the number of partitions must divide P = 12; valid values: 1, 2, 3, 4, 6, 12");
    BOOST_TEST(msg(4, 0) == "-L 0: the number of partitions must divide P = 4; valid values: 1, 2, 4");
    BOOST_TEST(msg(4, 8) == "-L 8: the number of partitions must divide P = 4; valid values: 1, 2, 4");
    BOOST_TEST(msg(0, 1) == "-P 0: the number of processors must be at least 1");
    BOOST_TEST(msg(6, 3).empty());
}

BOOST_AUTO_TEST_CASE(bad_options_fail_with_one_message_naming_the_option) {
    small_series d;
    auto o = small_options(4, 2);
    BOOST_TEST(message_of(d.s, o).empty());
    o.io.readahead = -1;
    BOOST_TEST(message_of(d.s, o) == "--readahead -1: must be 0 or more");
    o = small_options(6, 2);
    o.flow.compositor = composite::strategy::binary_swap;
    BOOST_TEST(message_of(d.s, o) ==
               "--compositor binary-swap needs a group size that is a power of two, not 3; use direct-send or auto");
    o = small_options(2, 1);
    o.flow.dist = pipeline::distribution::direct;
    BOOST_TEST(message_of(d.s, o).find("--distribution direct needs a bricked store") == 0);
    o = small_options(2, 1);
    o.steps = pipeline::step_selection{0, 5, 1};
    BOOST_TEST(message_of(d.s, o) == "--steps 0:5: the series has steps 0 to 4");
    o = small_options(2, 1);
    o.only_frames = {0, 5};
    BOOST_TEST(message_of(d.s, o) == "frame 5 is not on the timeline (frames 0 to 4)");
    o = small_options(2, 1);
    o.io.bandwidth_mbps = -1;
    BOOST_TEST(message_of(d.s, o) == "--io-bandwidth: must be 0 (unlimited) or a finite rate of at least 0.001 MB/s");
    o = small_options(2, 1);
    o.view.render.ert = 0;
    BOOST_TEST(message_of(d.s, o) == "--ert: the termination opacity must be in (0, 1]");
    o = small_options(2, 1);
    o.view.render.step_voxels = 65;
    BOOST_TEST(message_of(d.s, o) == "--step: the sample distance must be in (0, 64] voxels");
}

BOOST_AUTO_TEST_CASE(derived_sizes_are_those_docs_pipeline_md_gives) {
    small_series d;
    auto o = small_options(6, 3);
    o.io.readahead = 2;
    pipeline::run_plan p = pipeline::make_plan(d.s, o);
    BOOST_TEST(p.flow.part.group_size() == 2);
    BOOST_TEST(p.flow.window == 2);
    BOOST_TEST(p.flow.data_capacity == 1u);
    BOOST_TEST(p.flow.peer_capacity == 8u);           // 4 x group size
    BOOST_TEST(p.flow.host_capacity == 14u);          // 2P + 2
    BOOST_TEST(p.io.pool_steps == 4);               // K + 2
    BOOST_TEST(p.flow.frames_in_flight_bound == 15);  // K + 1 + L (window + 2) = 2 + 1 + 3 * 4
    // Steps: the pool and the step being decoded. Bricks: 8 bytes a voxel of each data box (two
    // bricks of 12x10x8, cut at x = 6: x 0..7 and 5..11 with the ghost layer, 640 + 560 voxels),
    // for the window of 2 frames, in each of the 3 groups. Images of 40x36 at 16 bytes a pixel:
    // P (window + 1) at the nodes, L (window + 2) + 1 at the host. Nodes: 1 MiB each and the host.
    BOOST_TEST(p.memory_bytes == d.s.voxel_bytes() * 5 + 8 * 2 * 3 * (640 + 560) + 16 * 40 * 36 * (6 * 3 + 3 * 4 + 1) +
                                     7 * pipeline::node_overhead_bytes);
    o.flow.sync = pipeline::sync_mode::lockstep;
    o.flow.dist = pipeline::distribution::slices;
    p = pipeline::make_plan(d.s, o);
    BOOST_TEST(p.flow.window == 1);
    BOOST_TEST(p.flow.data_capacity == 16u);
    BOOST_TEST(p.flow.frames_in_flight_bound == 12);  // 2 + 1 + 3 * 3
}

BOOST_AUTO_TEST_CASE(frames_map_to_the_timeline_frames_asked_for_and_go_round_robin_by_position) {
    small_series d;
    auto o = small_options(2, 2);
    o.only_frames = {1, 3, 4};  // what --resume passes when frames 0 and 2 exist
    const pipeline::run_plan p = pipeline::make_plan(d.s, o);
    BOOST_TEST(p.frames() == 3);
    BOOST_TEST(p.point(0).number == 1);
    BOOST_TEST(p.point(0).step0 == 1);
    BOOST_TEST(p.point(2).step0 == 4);
    BOOST_TEST((p.read_steps == std::vector<int>{1, 3, 4}));
    // by frame, not by step: steps 1 and 3 are both odd, but frames 0 and 1 go to groups 0 and 1
    BOOST_TEST(p.flow.part.group_for_frame(0) == 0);
    BOOST_TEST(p.flow.part.group_for_frame(1) == 1);
    BOOST_TEST(p.flow.part.group_for_frame(2) == 0);
    // the orbit turns by timeline frame, so a resumed frame equals the whole run's frame
    BOOST_TEST(p.camera_for(p.point(1)).eye == render::make_camera(o.view.camera, d.s.dims, d.s.spacing, 3).eye,
               boost::test_tools::per_element());
    o.only_frames.clear();
    BOOST_TEST(pipeline::make_plan(d.s, o).frames() == 5);
}

BOOST_AUTO_TEST_CASE(every_enum_table_round_trips) {
    check_round_trip(pipeline::distribution_names);
    check_round_trip(pipeline::sync_mode_names);
    check_round_trip(pipeline::frame_format_names);
    check_round_trip(io::backend_kind_names);
    check_round_trip(runtime::pin_mode_names);
    check_round_trip(composite::strategy_names);
    check_round_trip(model::criterion_names);
    check_round_trip(render::sampling_names);
    BOOST_TEST(names_in(pipeline::distribution_names) == "slices, bricks or direct");
}

BOOST_AUTO_TEST_SUITE_END()

BOOST_AUTO_TEST_SUITE(plan_parts)

// The combinations of outputs that only the CLI used to check: make_plan refuses them now, before
// it makes the output directory.
BOOST_AUTO_TEST_CASE(make_plan_refuses_output_combinations_and_files_it_cannot_write_before_the_directory_exists) {
    small_series d;
    auto with = [&](auto change) {
        auto o = small_options(2, 1);
        o.output.write_frames = true;
        o.output.out_dir = d.dir.path() / "out";
        o.output.format = pipeline::frame_format::png;
        change(o);
        return message_of(d.s, o);
    };
    BOOST_TEST(with([](pipeline::options& o) {
                   o.output.write_frames = false;
                   o.output.resume = true;
               }) == "--resume needs frames: it cannot go with --no-output");
    BOOST_TEST(with([](pipeline::options& o) { o.output.movie_settings.crf = 20; }) ==
               "--crf 20: sets the quality of a --movie; give --movie FILE too");
    BOOST_TEST(with([](pipeline::options& o) {
                   o.output.movie = "m.webm";
                   o.output.movie_settings.crf = 64;
               }) == "--crf 64: expected 0 to 63 for VP9 (m.webm)");
    BOOST_TEST(with([](pipeline::options& o) {
                   o.output.movie = "m.mp4";
                   o.output.resume = true;
                   o.output.format = pipeline::frame_format::exr;
               }) == "--movie m.mp4 with --resume: the movie is made from the PNG frame files, so it needs --format png or both, "
                     "not exr");
    BOOST_TEST(with([](pipeline::options& o) {
                   o.output.contact_sheet = "sheet.png";
                   o.output.format = pipeline::frame_format::none;
                   o.output.movie = "m.mp4";
               }) == "--contact-sheet sheet.png: needs frame files (not --no-output or --format none)");
    BOOST_TEST(with([](pipeline::options& o) { o.output.contact_sheet = "sheet.jpg"; }) ==
               "--contact-sheet sheet.jpg: expected a .png file");
    BOOST_TEST(with([](pipeline::options& o) { o.output.sheet_tiles = 0; }) == "--contact-sheet-frames 0: expected 1 to 1024");
    const std::string missing = (d.dir.path() / "no-such-dir" / "m.csv").string();
    BOOST_TEST(with([&](pipeline::options& o) { o.output.metrics_csv = missing; }) ==
               "--metrics " + missing + ": the directory " + (d.dir.path() / "no-such-dir").string() + " does not exist");
    BOOST_TEST(with([&](pipeline::options& o) { o.output.summary_csv = missing; }) ==
               "--summary " + missing + ": the directory " + (d.dir.path() / "no-such-dir").string() + " does not exist");
    // Every one of them refused before the output directory was made.
    BOOST_TEST(!std::filesystem::exists(d.dir.path() / "out"));
    // And a run that asks nothing wrong has it made.
    BOOST_TEST(with([](pipeline::options&) {}).empty());
    BOOST_TEST(std::filesystem::is_directory(d.dir.path() / "out"));
}

BOOST_AUTO_TEST_CASE(the_plan_holds_each_part_as_asked_and_an_auto_plan_allows_every_divisor_of_p) {
    small_series d;
    auto o = small_options(4, 0);  // -L auto
    o.io.readahead = 3;
    o.io.bandwidth_mbps = 5;
    o.view.render.step_voxels = 0.5;
    o.output.background = {0.25f, 0.5f, 0.75f};
    o.flow.sync = pipeline::sync_mode::lockstep;
    o.output.variable = "vorticity";
    const pipeline::run_plan p = pipeline::make_plan(d.s, o);
    BOOST_TEST(p.flow.auto_partitions());
    BOOST_TEST(p.flow.allowed_L == std::vector<int>({1, 2, 4}), boost::test_tools::per_element());
    BOOST_TEST(p.flow.part.groups() == 4);  // the calibration starts at the most groups
    BOOST_TEST(p.may_regroup());
    BOOST_TEST(p.flow.window == 1);  // lockstep
    BOOST_TEST(p.io.readahead == 3);
    BOOST_TEST(p.io.bandwidth_mbps == 5.0);
    BOOST_TEST(p.view.render.step_voxels == 0.5);
    BOOST_TEST(p.output.background[2] == 0.75f);
    BOOST_TEST(p.output.variable == "vorticity");  // as asked (empty: the series' own)
    // A fixed L allows that one, and the regroup_to ones.
    o.flow.partitions = 2;
    BOOST_TEST(pipeline::make_plan(d.s, o).flow.allowed_L == std::vector<int>({2}), boost::test_tools::per_element());
    o.flow.regroup_to = {4};
    BOOST_TEST(pipeline::make_plan(d.s, o).flow.allowed_L == std::vector<int>({2, 4}), boost::test_tools::per_element());
    o.flow.regroup_to = {3};
    BOOST_TEST(message_of(d.s, o) == "-L 3: the number of partitions must divide P = 4; valid values: 1, 2, 4");
}

BOOST_AUTO_TEST_SUITE_END()
