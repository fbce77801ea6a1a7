// End to end: every frame of the pipeline equals the frame of its step rendered alone, for
// every partitioning, distribution, sync mode, I/O backend and read-ahead depth.
#include <boost/test/unit_test.hpp>

#include "common/divisors.hpp"
#include "common/error.hpp"
#include "fixture.hpp"
#include "support/uring_probe.hpp"
#include "metrics/metrics.hpp"
#include "runtime/partition.hpp"

using namespace tvvr;
using namespace tvvr::testing;
namespace utf = boost::unit_test;

namespace {

struct synth_series {
    temp_dir dir;
    series s;
    std::vector<tvvr::image> reference;
    synth_series(dims3 d, int steps, const pipeline::options& o) {
        write_synth_series(dir.path() / "plain", d, scalar_type::f32, steps);
        s = open_series({(dir.path() / "plain").string()});
        for (int i = 0; i < steps; ++i) reference.push_back(reference_frame(s, i, o));
    }
    // A bricked store for groups of n nodes (the direct distribution).
    series bricked(int n) {
        const auto out = dir.path() / ("bricked" + std::to_string(n));
        if (!std::filesystem::exists(out)) convert_to_bricked(s, out, n, pipeline::resolve_range(s, {}).range);
        return open_series({out.string()});
    }
};

void check_frames(const synth_series& data, const captured& c, const std::string& what) {
    BOOST_TEST_CONTEXT(what) {
        BOOST_TEST(c.mixed == 0);
        BOOST_TEST(c.frames.size() == data.reference.size());
        for (const auto& [step, img] : c.frames) {
            const float diff = max_difference(img, data.reference[static_cast<std::size_t>(step)]);
            BOOST_TEST(diff <= 1e-5f, "step " << step << " differs by " << diff);
        }
        BOOST_TEST(c.result.log.frames.size() == data.reference.size());
    }
}

}  // namespace

BOOST_AUTO_TEST_SUITE(animator)

BOOST_AUTO_TEST_CASE(every_partitioning_distribution_and_sync_renders_the_single_node_frames, *utf::timeout(240)) {
    const auto base = small_options(1, 1);
    synth_series data({21, 18, 24}, 5, base);
    for (int p : {1, 2, 4}) {
        for (int l : divisors(p)) {
            for (auto dist : {pipeline::distribution::slices, pipeline::distribution::bricks, pipeline::distribution::direct}) {
                for (auto sync : {pipeline::sync_mode::dataflow, pipeline::sync_mode::lockstep}) {
                    auto o = small_options(p, l);
                    o.flow.dist = dist;
                    o.flow.sync = sync;
                    const series s = dist == pipeline::distribution::direct ? data.bricked(p / l) : data.s;
                    const captured c = run_capturing(s, o);
                    check_frames(data, c,
                                 "P=" + std::to_string(p) + " L=" + std::to_string(l) + " " + pipeline::distribution_name(dist) +
                                     " " + pipeline::sync_name(sync));
                }
            }
        }
    }
}

BOOST_AUTO_TEST_CASE(preintegrated_frames_of_every_partitioning_equal_the_single_node_frames, *utf::timeout(120)) {
    // A segment that crosses a brick face takes its front value from the ghost layer the host or
    // the bricked store delivers with the brick.
    auto base = small_options(1, 1);
    base.view.render.preintegrated = true;
    synth_series data({21, 18, 24}, 3, base);
    for (const auto& [p, l] : {std::pair{2, 1}, std::pair{4, 1}, std::pair{4, 2}})
        for (auto dist : {pipeline::distribution::slices, pipeline::distribution::bricks, pipeline::distribution::direct}) {
            auto o = small_options(p, l);
            o.view.render.preintegrated = true;
            o.flow.dist = dist;
            const series s = dist == pipeline::distribution::direct ? data.bricked(p / l) : data.s;
            check_frames(data, run_capturing(s, o),
                         "preintegrated P=" + std::to_string(p) + " L=" + std::to_string(l) + " " + pipeline::distribution_name(dist));
        }
    // And the frames are not the one-sample frames (else the comparison proves nothing new).
    const auto plain = small_options(1, 1);
    BOOST_TEST(max_difference(data.reference[1], reference_frame(data.s, 1, plain)) > 1e-3f);
}

BOOST_AUTO_TEST_CASE(a_run_that_regroups_at_every_frame_renders_each_frame_once_as_the_single_node_frame,
                     *utf::timeout(240)) {
    const auto base = small_options(1, 1);
    synth_series data({21, 18, 24}, 13, base);
    for (auto dist : {pipeline::distribution::slices, pipeline::distribution::bricks}) {
        for (auto sync : {pipeline::sync_mode::dataflow, pipeline::sync_mode::lockstep}) {
            for (int k : {0, 2}) {
                auto o = small_options(4, 1);
                o.flow.regroup_to = {2, 4};
                o.flow.dist = dist;
                o.flow.sync = sync;
                o.io.readahead = k;
                // L = 1, 2, 4, 2, 1, ... : every change between two neighbours, both ways, while
                // the frames of the L before are still in flight.
                std::vector<int> asked;
                const pipeline::regroup_fn regroup = [&asked](int frame, int L, const std::vector<metrics::frame_record>&) {
                    static constexpr int cycle[] = {1, 2, 4, 2};
                    const int next = cycle[frame % 4];
                    BOOST_TEST(L == (frame == 0 ? 1 : cycle[(frame - 1) % 4]));
                    asked.push_back(next);
                    return next;
                };
                captured c;
                pipeline::run_hooks hooks;
                hooks.on_image = [&c](int step, const tvvr::image& img) {
                    if (!c.frames.emplace(step, img).second) ++c.mixed;
                };
                c.result = pipeline::animate(pipeline::make_plan(data.s, o), {}, hooks, regroup);
                const std::string what = std::string(pipeline::distribution_name(dist)) + " " + pipeline::sync_name(sync) +
                                         " K=" + std::to_string(k);
                check_frames(data, c, what);
                BOOST_TEST_CONTEXT(what) {
                    BOOST_TEST(asked.size() == data.reference.size());
                    for (const auto& f : c.result.log.frames) {
                        BOOST_TEST(f.partitions == asked[static_cast<std::size_t>(f.step)]);
                        BOOST_TEST(f.group == f.step % f.partitions);
                    }
                    BOOST_TEST(c.result.max_frames_in_flight <= c.result.frames_in_flight_bound);
                    for (const auto& n : c.result.log.nodes) BOOST_TEST(n.busy[static_cast<std::size_t>(metrics::stage::raycast)] > 0);
                }
            }
        }
    }
    // A bricked store serves one group size: such a run cannot regroup.
    auto o = small_options(2, 1);
    o.flow.regroup_to = {2};
    o.flow.dist = pipeline::distribution::direct;
    const series b = data.bricked(2);
    BOOST_CHECK_THROW((void)pipeline::make_plan(b, o), tvvr::error);
}

void check_read_ahead_depths(io::backend_kind backend) {
    const auto base = small_options(1, 1);
    synth_series data({20, 20, 20}, 6, base);
    {
        for (int k : {0, 1, 3}) {
            for (auto [p, l] : {std::pair{2, 1}, {2, 2}, {4, 2}}) {
                auto o = small_options(p, l);
                o.io.backend = backend;
                o.io.readahead = k;
                const captured c = run_capturing(data.s, o);
                check_frames(data, c, std::string(io::backend_name(backend)) + " K=" + std::to_string(k) + " P=" +
                                          std::to_string(p) + " L=" + std::to_string(l));
                BOOST_TEST((c.result.backend == backend));
            }
        }
    }
}

BOOST_AUTO_TEST_CASE(with_uring_read_ahead_depths_render_the_same_frames,
                     *utf::timeout(240) * utf::precondition(tvvr::test::needs_io_uring)) {
    check_read_ahead_depths(io::backend_kind::uring);
}

BOOST_AUTO_TEST_CASE(with_pread_read_ahead_depths_render_the_same_frames, *utf::timeout(240)) {
    check_read_ahead_depths(io::backend_kind::pread);
}

BOOST_AUTO_TEST_CASE(binary_swap_and_direct_send_agree_with_the_single_node_frames, *utf::timeout(120)) {
    const auto base = small_options(1, 1);
    synth_series data({24, 16, 20}, 3, base);
    for (auto strategy : {composite::strategy::binary_swap, composite::strategy::direct_send}) {
        auto o = small_options(4, 1);
        o.flow.compositor = strategy;
        check_frames(data, run_capturing(data.s, o), strategy == composite::strategy::binary_swap ? "binary swap" : "direct send");
    }
    auto o = small_options(3, 1);  // a group of 3: direct send
    check_frames(data, run_capturing(data.s, o), "P=3 direct send");
}

BOOST_AUTO_TEST_CASE(two_hundred_tiny_steps_never_mix_and_stay_within_the_memory_bound, *utf::timeout(240)) {
    const auto base = small_options(1, 1);
    synth_series data({8, 8, 8}, 200, base);
    for (int k : {0, 2}) {
        auto o = small_options(4, 4);
        o.io.readahead = k;
        const captured c = run_capturing(data.s, o);
        check_frames(data, c, "P=4 L=4 K=" + std::to_string(k));
        BOOST_TEST(c.result.max_frames_in_flight >= 1);
        BOOST_TEST(c.result.max_frames_in_flight <= c.result.frames_in_flight_bound,
                   c.result.max_frames_in_flight << " frames in flight, bound " << c.result.frames_in_flight_bound);
    }
}

BOOST_AUTO_TEST_CASE(the_log_holds_one_ordered_record_per_frame_and_per_node, *utf::timeout(60)) {
    const auto base = small_options(1, 1);
    synth_series data({16, 16, 16}, 6, base);
    auto o = small_options(4, 2);
    const captured c = run_capturing(data.s, o);
    const auto& log = c.result.log;
    BOOST_TEST(log.nodes.size() == 4u);
    BOOST_TEST(log.frames.size() == 6u);
    for (const auto& f : log.frames) {
        BOOST_TEST_CONTEXT("step " << f.step) {
            BOOST_TEST(f.group == f.step % 2);
            BOOST_TEST(f.read_start <= f.read_end);
            BOOST_TEST(f.read_end <= f.distributed);
            BOOST_TEST(f.distributed <= f.init_end);
            BOOST_TEST(f.init_end <= f.raycast_end);
            BOOST_TEST(f.raycast_end <= f.composite_end);
            BOOST_TEST(f.composite_end <= f.assembled);
            BOOST_TEST(std::isnan(f.written));  // no output: frames appear when assembled
        }
    }
    for (const auto& n : log.nodes) BOOST_TEST(n[metrics::stage::raycast] > 0.0);
    const metrics::derived d = metrics::derive(log);
    BOOST_TEST(d.startup_latency_s > 0.0);
    BOOST_TEST(d.overall_s >= d.startup_latency_s);
}

BOOST_AUTO_TEST_SUITE_END()
