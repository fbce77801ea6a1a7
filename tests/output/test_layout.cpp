// Annotation layout: tick values and labels of a range, the time label, frame-relative geometry.
#include <boost/test/unit_test.hpp>

#include <optional>
#include <string>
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

BOOST_AUTO_TEST_CASE(log_ticks_sit_at_the_decades_inside_the_range_and_never_too_many) {
    const std::vector<double> every{1e-12, 1e-11, 1e-10, 1e-9, 1e-8, 1e-7, 1e-6, 1e-5, 1e-4, 1e-3, 1e-2};
    const auto all = log_ticks(1e-12, 1e-2, 11);
    BOOST_TEST_REQUIRE(all.size() == every.size());
    for (std::size_t i = 0; i < all.size(); ++i) BOOST_TEST(all[i] == every[i], tt::tolerance(1e-9));
    // Six of them: every second decade, from the lowest.
    const auto six = log_ticks(1e-12, 1e-2, 6);
    const std::vector<double> want{1e-12, 1e-10, 1e-8, 1e-6, 1e-4, 1e-2};
    BOOST_TEST_REQUIRE(six.size() == want.size());
    for (std::size_t i = 0; i < six.size(); ++i) BOOST_TEST(six[i] == want[i], tt::tolerance(1e-9));
    // A range that ends at a decade as a float keeps that tick (0.01f is 0.00999999978).
    BOOST_TEST(log_ticks(static_cast<float>(1e-12), static_cast<float>(1e-2), 11).size() == 11u);
    for (int n = 2; n <= 12; ++n) {
        const auto v = log_ticks(3e-9, 7e5, n);
        BOOST_TEST(static_cast<int>(v.size()) <= n);
        BOOST_TEST(v.size() >= 2u);
    }
    // Less than two decades inside: 1, 2 and 5 times the powers of ten.
    const auto narrow = log_ticks(1.5, 60, 8);
    const std::vector<double> want_narrow{2, 5, 10, 20, 50};
    BOOST_TEST_REQUIRE(narrow.size() == want_narrow.size());
    for (std::size_t i = 0; i < narrow.size(); ++i) BOOST_TEST(narrow[i] == want_narrow[i], tt::tolerance(1e-12));
    BOOST_TEST(log_tick_label(1e-12) == "1e-12");
    BOOST_TEST(log_tick_label(0.01) == "0.01");
    BOOST_TEST(log_tick_label(100) == "100");
    BOOST_TEST(log_tick_label(1e6) == "1e6");
    BOOST_TEST(log_tick_label(2e-5) == "2e-5");
}

BOOST_AUTO_TEST_CASE(the_legend_caption_names_the_array_its_component_and_its_units_as_paraview_does) {
    BOOST_TEST(legend_caption("velocity", 3, -1, "") == "velocity Magnitude");
    BOOST_TEST(legend_caption("velocity", 3, 0, "") == "velocity X");
    BOOST_TEST(legend_caption("velocity", 3, 2, "m/s") == "velocity Z (m/s)");
    BOOST_TEST(legend_caption("moments", 6, 3, "") == "moments 3");
    BOOST_TEST(legend_caption("T", 1, 0, "K") == "T (K)");
    BOOST_TEST(legend_caption("Y_OH", 1, 0, "1") == "Y_OH");  // CF's dimensionless unit
    BOOST_TEST(legend_caption("/fields/density", 1, 0, "kg/m^3", true) == "density (kg/m^3)");
    BOOST_TEST(legend_caption("", 1, 0, "") == "");
}

BOOST_AUTO_TEST_CASE(the_time_label_carries_the_series_time_units_and_the_options_over_them) {
    // CF "seconds since ...": in s, or in ms, us, ns where the times are all under 0.1 s.
    const time_axis s = make_time_axis("", "", "seconds since 2020-01-01 00:00:00", 0.75, true);
    BOOST_TEST(time_label(s, 0.25, 1, 4) == "t = 0.25 s");
    const time_axis ms = make_time_axis("", "", "seconds since 2020-01-01", 0.0004, true);
    BOOST_TEST(time_label(ms, 0.0004, 1, 2) == "t = 0.40 ms");
    BOOST_TEST(time_label(ms, 0.0, 0, 2) == "t = 0.00 ms");
    BOOST_TEST(time_label(make_time_axis("", "", "s", 3e-8, true), 3e-8, 1, 2) == "t = 30.00 ns");
    BOOST_TEST(time_label(make_time_axis("", "", "ms", 0.4, true), 0.4, 1, 2) == "t = 0.40 ms");
    BOOST_TEST(time_label(make_time_axis("", "", "days since 2000-01-01 00:00:00", 0.75, true), 0.25, 1, 3) == "t = 0.25 d");
    BOOST_TEST(time_label(make_time_axis("", "", "iterations", 40, true), 40, 1, 3) == "t = 40.00 iterations");
    BOOST_TEST(time_label(make_time_axis("", "", "", 40, true), 40, 1, 3) == "t = 40.00");
    // --time-units converts between time units, names units the files do not give, or drops them.
    BOOST_TEST(time_label(make_time_axis("", "us", "seconds since 2020-01-01", 0.0004, true), 0.0004, 1, 2) == "t = 400.00 us");
    BOOST_TEST(time_label(make_time_axis("", "h", "days since 2000-01-01", 1, true), 0.5, 1, 2) == "t = 12.00 h");
    BOOST_TEST(time_label(make_time_axis("", "Myr", "", 1, true), 0.5, 1, 2) == "t = 0.50 Myr");
    BOOST_TEST(time_label(make_time_axis("", "none", "seconds since 2020-01-01", 1, true), 0.5, 1, 2) == "t = 0.50");
    // --time-format: printf-style, the units after it.
    BOOST_TEST(time_label(make_time_axis("time %.1e", "", "s", 1, true), 0.5, 1, 2) == "time 5.0e-01 s");
    BOOST_TEST(time_label(make_time_axis("%6.3f%%", "none", "s", 1, true), 0.5, 1, 2) == " 0.500%");
    // Frames without a physical time are labelled by step, whatever the axis.
    BOOST_TEST(time_label(ms, std::nullopt, 3, 8) == "step 4 / 8");
    auto refused = [](const std::string& format, const std::string& units, const std::string& series, bool times,
                      const std::string& message) {
        BOOST_CHECK_EXCEPTION(make_time_axis(format, units, series, 1, times), tvvr::usage_error,
                              [&](const tvvr::usage_error& e) { return std::string(e.what()).find(message) != std::string::npos; });
    };
    refused("%s", "", "s", true, "--time-format %s: expected printf-style text with one conversion");
    refused("%f and %f", "", "s", true, "--time-format %f and %f: expected");
    refused("%n", "", "s", true, "--time-format %n: expected");
    refused("%*f", "", "s", true, "--time-format %*f: expected");
    refused("%123f", "", "s", true, "--time-format %123f: expected");
    refused("t", "", "s", true, "--time-format t: expected");
    refused("", "parsec", "seconds since 2020-01-01", true, "--time-units parsec: cannot convert the series' times from");
    refused("", "s", "iterations", true, "--time-units s: cannot convert");
    refused("%.2f", "", "", false, "--time-format %.2f: the series has no physical times");
    refused("", "s", "", false, "--time-units s: the series has no physical times");
}

BOOST_AUTO_TEST_SUITE_END()
