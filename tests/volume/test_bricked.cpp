// The bricked store and box copies: every brick read back equals its region of the original.
#include <boost/test/unit_test.hpp>

#include <cstring>
#include <fstream>

#include "common/error.hpp"
#include "support/temp_dir.hpp"
#include "volume/bricked.hpp"
#include "volume/series.hpp"
#include "volume/synth.hpp"

using namespace tvvr;

BOOST_AUTO_TEST_SUITE(bricked)

BOOST_AUTO_TEST_CASE(extract_box_copies_exactly_the_voxels_of_the_box) {
    const dims3 d{5, 4, 3};
    std::vector<std::byte> v(static_cast<std::size_t>(d.count()) * 2);
    for (std::size_t i = 0; i < v.size() / 2; ++i) {
        const auto x = static_cast<std::uint16_t>(i);
        std::memcpy(v.data() + 2 * i, &x, 2);
    }
    const box3 b{{1, 2, 0}, {4, 4, 2}};
    const auto out = extract_box(v, d, scalar_type::u16, b);
    BOOST_REQUIRE(out.size() == 3u * 2 * 2 * 2);
    std::size_t k = 0;
    for (int z = 0; z < 2; ++z)
        for (int y = 2; y < 4; ++y)
            for (int x = 1; x < 4; ++x, ++k) {
                std::uint16_t got;
                std::memcpy(&got, out.data() + 2 * k, 2);
                BOOST_TEST(got == (z * 4 + y) * 5 + x);
            }
    BOOST_CHECK_THROW(extract_box(v, d, scalar_type::u16, box3{{0, 0, 0}, {6, 1, 1}}), tvvr::error);
}

BOOST_AUTO_TEST_CASE(every_brick_read_back_equals_its_region_with_ghost_layer) {
    test::temp_dir src, dst;
    const dims3 d{23, 17, 11};  // odd sizes: bricks of unequal shapes
    write_synth_series(src.path(), d, scalar_type::f32, 3);
    const series in = open_series({src.path().string()});
    for (int n : {1, 3, 4, 7}) {
        const auto out = dst / ("n" + std::to_string(n));
        convert_to_bricked(in, out, n, {0, 1});
        const series s = open_series({out.string()});
        BOOST_REQUIRE(s.bricked.has_value());
        BOOST_TEST(s.bricked->decomp.size() == n);
        BOOST_TEST(s.size() == 3);
        for (int step = 0; step < 3; ++step) {
            const auto whole = read_step(in, step);
            for (int b = 0; b < n; ++b) {
                const auto& e = s.bricked->bricks[static_cast<std::size_t>(b)];
                BOOST_TEST(e.offset % bricked_alignment == 0u);
                BOOST_TEST((e.box == decompose(d, n).data_box(b)));
                std::vector<std::byte> got(e.length);
                std::ifstream f(s.steps[static_cast<std::size_t>(step)].data, std::ios::binary);
                f.seekg(static_cast<std::streamoff>(e.offset));
                f.read(reinterpret_cast<char*>(got.data()), static_cast<std::streamsize>(got.size()));
                BOOST_TEST_INFO("n=" << n << " step=" << step << " brick=" << b);
                BOOST_TEST((got == extract_box(whole, d, scalar_type::f32, e.box)));
            }
            // decode_step of a bricked step reassembles the original volume
            BOOST_TEST((read_step(s, step) == whole));
        }
    }
}

BOOST_AUTO_TEST_CASE(a_bricked_store_keeps_the_origin_and_each_steps_geometry) {
    test::temp_dir src, dst;
    write_synth_series(src.path(), {9, 8, 7}, scalar_type::u8, 3);
    series in = open_series({src.path().string()});
    in.origin = {10, -3, 2};
    in.step_geometry = {{in.spacing, in.origin}, {{2, 2, 2}, in.origin}, {in.spacing, {0, 4, 0}}};
    convert_to_bricked(in, dst / "store", 2, {0, 1});
    const series s = open_series({(dst / "store").string()});
    BOOST_TEST(s.origin == in.origin);
    for (int step = 0; step < 3; ++step) BOOST_TEST((s.geometry_of(step) == in.geometry_of(step)), "step " << step);
    // --spacing and --origin replace every step's.
    raw_options o;
    o.origin = std::array<double, 3>{1, 1, 1};
    const series t = open_series({(dst / "store").string()}, o);
    for (int step = 0; step < 3; ++step) BOOST_TEST((t.geometry_of(step).origin == *o.origin), "step " << step);
    BOOST_TEST(t.geometry_of(1).spacing[0] == 2.0);
    BOOST_TEST(t.geometry_override == "origin 1 1 1");
}

BOOST_AUTO_TEST_CASE(a_bricked_index_that_does_not_match_its_decomposition_is_refused) {
    test::temp_dir src, dst;
    write_synth_series(src.path(), {8, 8, 8}, scalar_type::u8, 1);
    convert_to_bricked(open_series({src.path().string()}), dst.path(), 2, {0, 255});
    std::ifstream in(dst / bricked_index_name);
    std::string text((std::istreambuf_iterator<char>(in)), {});
    const auto at = text.find("\"offset\": 0");
    BOOST_REQUIRE(at != std::string::npos);
    text.replace(at, 11, "\"offset\": 8");
    dst.write(bricked_index_name, text);
    BOOST_CHECK_THROW(open_series({dst.path().string()}), tvvr::error);
}

BOOST_AUTO_TEST_SUITE_END()
