// Annotation layout: tick values and labels of a range, the time label, frame-relative geometry.
#include <boost/test/unit_test.hpp>

#include <vector>

#include "common/error.hpp"
#include "output/annotate.hpp"
#include "output/layout.hpp"

using namespace tvvr;
using namespace tvvr::output;
namespace tt = boost::test_tools;

BOOST_AUTO_TEST_SUITE(layout)

BOOST_AUTO_TEST_CASE(ticks_of_0_to_10_are_every_2_and_include_both_ends) {
    const auto t = nice_ticks(0, 10, 6);
    const std::vector<double> want{0, 2, 4, 6, 8, 10};
    BOOST_TEST(t == want, tt::per_element());
}

BOOST_AUTO_TEST_CASE(ticks_are_round_values_inside_the_range_and_never_too_many) {
    const auto t = nice_ticks(0.013, 0.987, 5);
    const std::vector<double> want{0.2, 0.4, 0.6, 0.8};
    BOOST_TEST_REQUIRE(t.size() == want.size());
    for (std::size_t i = 0; i < t.size(); ++i) BOOST_TEST(t[i] == want[i], tt::tolerance(1e-12));
    const auto neg = nice_ticks(-3.7, 12.2, 4);  // steps of 5: -0, 5, 10
    const std::vector<double> want_neg{0, 5, 10};
    BOOST_TEST(neg == want_neg, tt::per_element());
    for (int n = 2; n <= 12; ++n) {
        const auto v = nice_ticks(-1234.5, 98765.4, n);
        BOOST_TEST(static_cast<int>(v.size()) <= n);
        BOOST_TEST(v.size() >= 2u);
        for (double x : v) BOOST_TEST((x >= -1234.5 && x <= 98765.4));
    }
    // Narrower than any round step that fits: the ends themselves.
    BOOST_TEST(nice_ticks(1.0001, 1.0002, 2).size() == 2u);
}

BOOST_AUTO_TEST_CASE(tick_labels_have_the_decimals_the_spacing_needs) {
    BOOST_TEST(tick_label(0.30000000000000004, 0.1) == "0.3");
    BOOST_TEST(tick_label(4, 2) == "4");
    BOOST_TEST(tick_label(2.5, 0.5) == "2.5");
    BOOST_TEST(tick_label(0.25, 0.05) == "0.25");
    BOOST_TEST(tick_label(-1e-17, 0.2) == "0.0");  // never "-0.0"
    BOOST_TEST(tick_label(2e7, 1e7) == "2e+07");
    BOOST_TEST(tick_label(0.0002, 0.0001) == "0.0002");
}

BOOST_AUTO_TEST_CASE(the_time_label_shows_physical_time_or_the_step_counted_from_one) {
    BOOST_TEST(time_label(12.5, 3, 32) == "t = 12.50");
    BOOST_TEST(time_label(0.0, 0, 32) == "t = 0.00");
    BOOST_TEST(time_label(std::nullopt, 11, 32) == "step 12 / 32");
    BOOST_TEST(time_label(0.00125, 1, 4) == "t = 1.250e-03");
}

BOOST_AUTO_TEST_CASE(layout_scales_with_the_frame_and_the_legend_stays_inside) {
    for (auto [w, h] : {std::pair{64, 48}, {256, 256}, {1920, 1080}, {333, 777}}) {
        const annotation_layout l = layout_for(w, h);
        BOOST_TEST(l.font_px >= 9);
        BOOST_TEST(l.bar_x > (w >= 128 ? w / 2 : 0));
        BOOST_TEST(l.bar_x + l.bar_w < w);
        BOOST_TEST(l.bar_y >= 0);
        BOOST_TEST(l.bar_y + l.bar_h <= h);
    }
    BOOST_TEST(layout_for(1024, 1024).font_px == 2 * layout_for(512, 512).font_px);
}

BOOST_AUTO_TEST_CASE(legend_rows_put_hi_at_the_top_and_lo_at_the_bottom) {
    BOOST_TEST(legend_row(10, 0, 10, 20, 101) == 20);
    BOOST_TEST(legend_row(0, 0, 10, 20, 101) == 120);
    BOOST_TEST(legend_row(5, 0, 10, 20, 101) == 70);
}

BOOST_AUTO_TEST_CASE(annotate_lists_parse_and_unknown_words_are_named) {
    const auto a = parse_annotations("time,outline");
    BOOST_TEST(a.time);
    BOOST_TEST(!a.legend);
    BOOST_TEST(a.outline);
    BOOST_TEST(!parse_annotations("none").any());
    BOOST_CHECK_EXCEPTION(parse_annotations("time,colourbar"), tvvr::error,
                          [](const tvvr::error& e) { return std::string(e.what()).find("\"colourbar\"") != std::string::npos; });
}

BOOST_AUTO_TEST_CASE(ink_is_dark_on_light_backgrounds_and_light_on_dark_ones) {
    BOOST_TEST(annotator::ink_for({1, 1, 1})[0] < 64);
    BOOST_TEST(annotator::ink_for({0, 0, 0})[0] > 192);
    BOOST_TEST(annotator::ink_for({0.1f, 0.1f, 0.15f})[0] > 192);
}

BOOST_AUTO_TEST_SUITE_END()
