// Honest accounting: a node's busy time counts only its computing, never a wait, so utilisation
// stays at most 1 however long the nodes wait for the host; every frame carries the L it ran at.
#include <boost/test/unit_test.hpp>

#include "fixture.hpp"
#include "metrics/metrics.hpp"

using namespace tvvr;
using namespace tvvr::testing;
namespace utf = boost::unit_test;

BOOST_AUTO_TEST_SUITE(accounting)

BOOST_AUTO_TEST_CASE(utilisation_stays_at_most_one_when_the_nodes_wait_for_a_slow_writer, *utf::timeout(120)) {
    temp_dir dir;
    write_synth_series(dir.path() / "s", {8, 8, 8}, scalar_type::f32, 10);
    const series s = open_series({(dir.path() / "s").string()});
    for (int L : {1}) {  // four nodes, one group: each step is four pieces for the host's inbox
        auto o = small_options(4, L);
        // Large frames of a tiny volume, written as EXR and PNG: the host's writer thread takes
        // several times longer per frame than the nodes take to render one, while the host's
        // own thread keeps distributing. So the nodes, two steps in their window, wait to hand
        // their pieces over; counting that wait as delivering once put utilisation at 110-137%.
        o.view.camera.width = o.view.camera.height = 512;
        o.output.write_frames = true;
        o.output.format = pipeline::frame_format::both;
        o.output.out_dir = dir.path() / ("out" + std::to_string(L));
        const auto r = pipeline::animate(s, o);
        const metrics::derived d = metrics::derive(r.log);
        BOOST_TEST_CONTEXT("L " << L) {
            BOOST_TEST(d.node_utilisation <= 1.0);
            for (const auto& n : r.log.nodes) {
                double busy = 0;
                for (double b : n.busy) busy += b;
                BOOST_TEST(busy <= d.overall_s, "node " << n.node << " busy " << busy << " s of " << d.overall_s);
                BOOST_TEST(n[metrics::stage::raycast] > 0.0);
            }
            for (const auto& f : r.log.frames) BOOST_TEST(f.partitions == L);
            // t_io is the read alone; the time after it is apart and never negative.
            BOOST_TEST(d.t_io_mean_s >= 0.0);
            BOOST_TEST(d.t_wait_mean_s >= 0.0);
        }
    }
}

BOOST_AUTO_TEST_SUITE_END()
