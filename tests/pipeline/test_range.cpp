// The value range: a burst in the middle steps of a series is not clipped by default (a scan of
// every step), and voxels outside an explicit range are counted per frame.
#include <boost/test/unit_test.hpp>

#include <cmath>

#include "fixture.hpp"
#include "volume/nrrd.hpp"

using namespace tvvr;
using namespace tvvr::testing;
namespace utf = boost::unit_test;

namespace {

// Five 8^3 float steps in [0, 1], with a burst up to 10 in 20 voxels of step 2. No min/max in
// the headers, so the range is a scan.
series burst_series(const temp_dir& dir) {
    const dims3 d{8, 8, 8};
    for (int s = 0; s < 5; ++s) {
        std::vector<float> v(512);
        for (std::size_t i = 0; i < v.size(); ++i) v[i] = static_cast<float>((i * 7 + s) % 100) / 99.0f;
        if (s == 2)
            for (std::size_t i = 100; i < 120; ++i) v[i] = 10.0f;
        write_nrrd(dir.path() / ("step_" + std::to_string(s) + ".nrrd"), d, scalar_type::f32,
                   std::as_bytes(std::span(v)));
    }
    return open_series({dir.path().string()});
}

}  // namespace

BOOST_AUTO_TEST_CASE(a_burst_in_the_middle_steps_sets_the_range_and_nothing_is_clipped, *utf::timeout(60)) {
    temp_dir dir;
    const series s = burst_series(dir);
    const auto c = run_capturing(s, small_options(2, 1));
    BOOST_TEST((c.result.range.source == range_source::scan));
    BOOST_TEST(c.result.range.scanned.size() == 5u);
    BOOST_TEST(c.result.range.range.hi == 10.0);
    BOOST_TEST_REQUIRE(c.result.log.frames.size() == 5u);
    for (const auto& f : c.result.log.frames) BOOST_TEST(f.clipped == 0.0, "step " << f.step);
}

BOOST_AUTO_TEST_CASE(voxels_outside_an_explicit_range_are_counted_per_frame, *utf::timeout(60)) {
    temp_dir dir;
    const series s = burst_series(dir);
    auto o = small_options(2, 1);
    o.range = value_range{0.0, 1.0};
    const auto c = run_capturing(s, o);
    BOOST_TEST((c.result.range.source == range_source::option));
    BOOST_TEST_REQUIRE(c.result.log.frames.size() == 5u);
    for (const auto& f : c.result.log.frames) BOOST_TEST(f.clipped == (f.step == 2 ? 20.0 : 0.0), "step " << f.step);
}
