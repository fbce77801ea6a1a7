// Transfer functions: presets, ParaView colour-map JSON, and the opacity-corrected table.
#include <boost/test/unit_test.hpp>

#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <unistd.h>

#include "common/error.hpp"
#include "render/transfer_function.hpp"

using namespace tvvr;
using namespace tvvr::render;

namespace {

struct temp_file {
    std::filesystem::path path;
    explicit temp_file(const std::string& text) {
        path = std::filesystem::temp_directory_path() / ("tvvr-tf-" + std::to_string(::getpid()) + "-" + std::to_string(counter++) + ".json");
        std::ofstream(path) << text;
    }
    ~temp_file() { std::filesystem::remove(path); }
    static inline int counter = 0;
};

bool names(const tvvr::error& e, const std::string& what) { return std::string(e.what()).find(what) != std::string::npos; }

}  // namespace

BOOST_AUTO_TEST_SUITE(transfer_functions)

BOOST_AUTO_TEST_CASE(a_paraview_colour_map_json_loads_with_its_points_in_data_units) {
    // The layout ParaView's colour map editor exports: a list holding one object.
    const temp_file f(R"([{
        "ColorSpace" : "RGB", "Name" : "test map", "NanColor" : [1, 1, 0],
        "RGBPoints" : [0, 0, 0, 1,  50, 0, 1, 0,  100, 1, 0, 0],
        "Points" : [0, 0, 0.5, 0,  100, 0.8, 0.5, 0]
    }])");
    const transfer_function tf = load_transfer_function(f.path.string(), {0, 100});
    BOOST_TEST(tf.name == "test map");
    const auto mid = tf.evaluate(0.5);
    BOOST_TEST(mid[0] == 0.0);
    BOOST_TEST(mid[1] == 1.0);
    BOOST_TEST(mid[2] == 0.0);
    BOOST_TEST(mid[3] == 0.4, boost::test_tools::tolerance(1e-12));
    const auto q = tf.evaluate(0.75);
    BOOST_TEST(q[0] == 0.5, boost::test_tools::tolerance(1e-12));
    BOOST_TEST(q[1] == 0.5, boost::test_tools::tolerance(1e-12));
}

BOOST_AUTO_TEST_CASE(with_tf_range_preset_the_value_range_places_paraview_points_as_data_values) {
    const temp_file f(R"({"RGBPoints" : [10, 0, 0, 0,  20, 1, 1, 1]})");
    tf_request req;
    req.preset_or_path = f.path.string();
    req.placement = tf_placement::preset_range;
    const transfer_function tf = load_transfer_function(req, {0, 40});
    BOOST_TEST(tf.evaluate(0.375)[0] == 0.5, boost::test_tools::tolerance(1e-12));  // data value 15
    BOOST_TEST(tf.evaluate(0.1)[0] == 0.0);                                          // below the first point
    BOOST_TEST(tf.evaluate(0.5)[3] == 0.2, boost::test_tools::tolerance(1e-12));     // default ramp's end
}

BOOST_AUTO_TEST_CASE(malformed_json_is_a_clear_error_naming_the_file) {
    const temp_file bad("[{\"RGBPoints\": [0, 0, 0");
    BOOST_CHECK_EXCEPTION(load_transfer_function(bad.path.string(), {0, 1}), tvvr::error,
                          [&](const tvvr::error& e) { return names(e, bad.path.string()) && names(e, "not valid JSON"); });
    const temp_file no_points(R"([{"Name": "x"}])");
    BOOST_CHECK_EXCEPTION(load_transfer_function(no_points.path.string(), {0, 1}), tvvr::error,
                          [](const tvvr::error& e) { return names(e, "no \"RGBPoints\""); });
    const temp_file ragged(R"({"RGBPoints": [0, 0, 0, 0, 1, 1]})");
    BOOST_CHECK_EXCEPTION(load_transfer_function(ragged.path.string(), {0, 1}), tvvr::error,
                          [](const tvvr::error& e) { return names(e, "multiple of 4"); });
    const temp_file text(R"({"RGBPoints": [0, 0, 0, "red"]})");
    BOOST_CHECK_EXCEPTION(load_transfer_function(text.path.string(), {0, 1}), tvvr::error,
                          [](const tvvr::error& e) { return names(e, "not a number"); });
    BOOST_CHECK_EXCEPTION(load_transfer_function("/nonexistent/map.json", {0, 1}), tvvr::error,
                          [](const tvvr::error& e) { return names(e, "/nonexistent/map.json") && names(e, "vorticity"); });
}

BOOST_AUTO_TEST_CASE(every_preset_loads_and_the_default_is_for_vorticity) {
    BOOST_TEST(load_transfer_function("", {0, 1}).name == "vorticity");
    for (const auto& n : preset_names()) {
        const auto tf = load_transfer_function(n, {0, 1});
        BOOST_TEST(!tf.colors.empty());
        BOOST_TEST(tf.evaluate(0.0)[3] == 0.0);  // the low end is clear in every preset
        BOOST_TEST(tf.evaluate(1.0)[3] > 0.0);
    }
}

BOOST_AUTO_TEST_CASE(the_table_corrects_opacity_for_the_step_and_knows_where_it_is_empty) {
    transfer_function tf;
    tf.colors = {{0, 1, 1, 1}, {1, 1, 1, 1}};
    tf.opacities = {{0, 0}, {0.5, 0}, {1, 0.5}};
    const tf_table t = make_table(tf, 2.0, 101);
    BOOST_TEST(t.entries[100][3] == 1 - std::pow(0.5, 2.0), boost::test_tools::tolerance(1e-6));
    BOOST_TEST(t.entries[100][0] == t.entries[100][3]);  // premultiplied white
    BOOST_TEST(!t.any_visible(0.0f, 0.49f));
    BOOST_TEST(t.any_visible(0.0f, 0.505f));
}

// Inputs the fuzzer (fuzz/fuzz_tf.cpp) found; each is also in fuzz/corpus/tf/.
BOOST_AUTO_TEST_CASE(a_number_too_large_for_a_double_is_invalid_json_not_an_internal_error) {
    // crash-number-overflow.json: nlohmann throws out_of_range, not parse_error, for 1e999.
    const temp_file f(R"({"RGBPoints":[0,0,0,0,1e999,1,1,1]})");
    BOOST_CHECK_EXCEPTION(load_transfer_function(f.path.string(), {0, 1}), tvvr::error,
                          [&](const tvvr::error& e) { return names(e, f.path.string()) && names(e, "not valid JSON"); });
}

BOOST_AUTO_TEST_CASE(colours_and_opacities_outside_0_1_are_refused) {
    // crash-colour-above-one.json: a green of 6.05 made table entries with rgb > alpha.
    const temp_file green(R"({"RGBPoints":[0,0.23,0.299,0.754,0.5,0.8685,6.05,0.865,1,0.706,0.016,0.15]})");
    BOOST_CHECK_EXCEPTION(load_transfer_function(green.path.string(), {0, 1}), tvvr::error,
                          [](const tvvr::error& e) { return names(e, "colour component 6.05") && names(e, "outside [0, 1]"); });
    const temp_file alpha(R"({"RGBPoints":[0,0,0,0,1,1,1,1],"Points":[0,0,0.5,0,1,-0.5,0.5,0]})");
    BOOST_CHECK_EXCEPTION(load_transfer_function(alpha.path.string(), {0, 1}), tvvr::error,
                          [](const tvvr::error& e) { return names(e, "opacity -0.5") && names(e, "outside [0, 1]"); });
}

BOOST_AUTO_TEST_CASE(an_x_value_that_cannot_be_placed_in_the_range_is_refused) {
    // 1e300 over a range 2e-300 wide normalizes to infinity; the table would hold NaN.
    // (With --tf-range preset: rescaled to the data range, the points always land in [0, 1].)
    const temp_file f(R"({"RGBPoints":[0,0,0,0,1e300,1,1,1]})");
    tf_request req;
    req.preset_or_path = f.path.string();
    req.placement = tf_placement::preset_range;
    BOOST_CHECK_EXCEPTION(load_transfer_function(req, {-1e-300, 1e-300}), tvvr::error,
                          [](const tvvr::error& e) { return names(e, "too far outside the value range"); });
}

BOOST_AUTO_TEST_CASE(every_fuzz_seed_loads_to_a_finite_premultiplied_table_or_is_refused) {
    const char* src = std::getenv("TVVR_SOURCE_DIR");
    BOOST_TEST_REQUIRE(src != nullptr);
    int loaded = 0, refused = 0;
    for (const auto& e : std::filesystem::directory_iterator(std::filesystem::path(src) / "fuzz/corpus/tf")) {
        try {
            const auto table = make_table(load_transfer_function(e.path().string(), {0, 1}), 0.5, 64);
            for (const auto& c : table.entries) {
                BOOST_TEST((c[3] >= 0.0f && c[3] <= 1.0f), e.path());
                for (int i = 0; i < 3; ++i) BOOST_TEST((c[static_cast<std::size_t>(i)] >= 0.0f && c[static_cast<std::size_t>(i)] <= c[3] + 1e-6f), e.path());
            }
            ++loaded;
        } catch (const tvvr::error& err) {
            BOOST_TEST(names(err, e.path().string()), err.what());
            ++refused;
        }
    }
    // The seeds hold both kinds: valid ParaView maps and malformed ones.
    BOOST_TEST(loaded >= 2);
    BOOST_TEST(refused >= 6);
}

BOOST_AUTO_TEST_CASE(blending_two_maps_interpolates_colour_in_their_space_and_opacity_linearly) {
    // Two RGB maps: the blend is the componentwise mix, the opacity the linear mix, at any value.
    transfer_function a, b;
    a.name = "a";
    b.name = "b";
    a.colors = {{0, 1, 0, 0}, {1, 0, 0, 1}};
    b.colors = {{0, 0, 1, 0}, {1, 1, 1, 1}};
    a.opacities = {{0, 0.0}, {1, 0.8}};
    b.opacities = {{0, 0.4}, {1, 0.4}};
    a.opacity_scale = 3.0;  // each map's own scale is not the blend's
    const transfer_function m = blend(a, b, 0.25, 1.2);
    BOOST_TEST(m.opacity_scale == 1.2);
    for (double x : {0.0, 0.3, 0.5, 1.0}) {
        a.opacity_scale = 1.0;
        const auto ca = a.evaluate(x), cb = b.evaluate(x), cm = m.evaluate(x);
        for (std::size_t k = 0; k < 3; ++k) BOOST_TEST(cm[k] == ca[k] + 0.25 * (cb[k] - ca[k]), boost::test_tools::tolerance(1e-9));
        BOOST_TEST(cm[3] == 1.2 * (ca[3] + 0.25 * (cb[3] - ca[3])), boost::test_tools::tolerance(1e-9));
    }
    // Two Lab maps mix in Lab; maps of different spaces too.
    a.space = b.space = colour_space::lab;
    const transfer_function l = blend(a, b, 0.5, 1.0);
    const auto c = l.evaluate(0.0);
    const rgb expect = interpolate(colour_space::lab, {1, 0, 0}, {0, 1, 0}, 0.5);
    for (std::size_t k = 0; k < 3; ++k) BOOST_TEST(c[k] == expect[k], boost::test_tools::tolerance(1e-9));
    b.space = colour_space::hsv;
    const auto d = blend(a, b, 0.5, 1.0).evaluate(0.0);
    for (std::size_t k = 0; k < 3; ++k) BOOST_TEST(d[k] == expect[k], boost::test_tools::tolerance(1e-9));
    // The ends are the maps themselves, and the blend moves continuously between them.
    const auto at0 = blend(a, b, 0.0, 1.0), at1 = blend(a, b, 1.0, 1.0);
    a.opacity_scale = 1.0;
    for (double x : {0.0, 511.0 / 1023.0, 1.0}) {  // sample points (between them: straight lines)
        BOOST_TEST(at0.evaluate(x)[0] == a.evaluate(x)[0], boost::test_tools::tolerance(1e-9));
        BOOST_TEST(at1.evaluate(x)[2] == b.evaluate(x)[2], boost::test_tools::tolerance(1e-9));
    }
    double worst = 0;
    for (double w = 0; w < 1.0; w += 0.01) {
        const auto p = blend(a, b, w, 1.0).evaluate(0.7), q = blend(a, b, w + 0.01, 1.0).evaluate(0.7);
        for (std::size_t k = 0; k < 4; ++k) worst = std::max(worst, std::fabs(p[k] - q[k]));
    }
    BOOST_TEST(worst < 0.05);
}

BOOST_AUTO_TEST_CASE(nan_color_and_nan_opacity_replace_the_maps_own_each_only_its_part) {
    tf_request rq;
    rq.preset_or_path = "Cool to Warm";  // NanColor [1, 1, 0], no NanOpacity: 1 (ParaView's default)
    const transfer_function plain = load_transfer_function(rq, {0, 1});
    BOOST_TEST_REQUIRE(plain.nan_color.has_value());
    BOOST_TEST(((*plain.nan_color) == std::array<double, 4>{1, 1, 0, 1}));
    rq.nan_opacity = 0.25;
    BOOST_TEST(((*load_transfer_function(rq, {0, 1}).nan_color) == std::array<double, 4>{1, 1, 0, 0.25}));
    rq.nan_color = std::array<double, 3>{0, 0.5, 1};
    BOOST_TEST(((*load_transfer_function(rq, {0, 1}).nan_color) == std::array<double, 4>{0, 0.5, 1, 0.25}));
    rq.nan_opacity.reset();
    BOOST_TEST(((*load_transfer_function(rq, {0, 1}).nan_color) == std::array<double, 4>{0, 0.5, 1, 1}));
    // A map without NanColor: --nan-color gives it one, opacity 1; its table's NaN entry is that
    // colour, premultiplied and corrected for the step like every entry.
    tf_request own;
    own.preset_or_path = "vorticity";
    BOOST_TEST(!load_transfer_function(own, {0, 1}).nan_color.has_value());
    own.nan_color = std::array<double, 3>{1, 0, 0};
    own.nan_opacity = 0.5;
    const tf_table t = make_table(load_transfer_function(own, {0, 1}), 2.0);
    BOOST_TEST(t.nan_entry[3] == 0.75f, boost::test_tools::tolerance(1e-6f));  // 1 - (1 - 0.5)^2
    BOOST_TEST(t.nan_entry[0] == 0.75f, boost::test_tools::tolerance(1e-6f));
    BOOST_TEST(t.nan_entry[1] == 0.0f);
    // --nan-opacity 0 on such a map: what it does already (transparent NaN), accepted.
    own.nan_color.reset();
    own.nan_opacity = 0.0;
    BOOST_TEST(!load_transfer_function(own, {0, 1}).nan_color.has_value());
}

BOOST_AUTO_TEST_CASE(a_nan_opacity_without_a_nan_colour_or_outside_0_to_1_is_refused_naming_the_option) {
    tf_request rq;
    rq.preset_or_path = "vorticity";
    rq.nan_opacity = 0.5;
    BOOST_CHECK_EXCEPTION(load_transfer_function(rq, {0, 1}), tvvr::error,
                          [](const tvvr::error& e) { return names(e, "--nan-opacity 0.5: preset \"vorticity\" has no NanColor"); });
    rq.preset_or_path = "Jet";
    rq.nan_opacity = 1.5;
    BOOST_CHECK_EXCEPTION(load_transfer_function(rq, {0, 1}), tvvr::error,
                          [](const tvvr::error& e) { return names(e, "--nan-opacity 1.5: must be in [0, 1]"); });
}

BOOST_AUTO_TEST_CASE(on_the_log_scale_a_map_is_placed_by_the_logarithms_and_a_range_not_positive_is_refused) {
    // ParaView's rescale in log space: the colour points' span covers log10 lo .. log10 hi, so the
    // normalized positions do not change (they are positions in log10 of the value).
    tf_request rq;
    rq.preset_or_path = "Cool to Warm";
    rq.scale = value_scale::log;
    const transfer_function lin = load_transfer_function("Cool to Warm", {1e-12, 1e-2});
    const transfer_function log = load_transfer_function(rq, {1e-12, 1e-2});
    BOOST_TEST((log.scale == value_scale::log));
    BOOST_TEST((log.colors == lin.colors));
    // --tf-range preset: x values are data values, placed by their logarithms.
    const temp_file f(R"({"RGBPoints": [1e-10, 0, 0, 0,  1e-6, 1, 1, 1]})");
    rq.preset_or_path = f.path.string();
    rq.placement = tf_placement::preset_range;
    const transfer_function placed = load_transfer_function(rq, {1e-12, 1e-2});
    BOOST_TEST(placed.colors.front().x == 0.2, boost::test_tools::tolerance(1e-12));
    BOOST_TEST(placed.colors.back().x == 0.6, boost::test_tools::tolerance(1e-12));
    BOOST_TEST(normalized(1e-7, {1e-12, 1e-2}, value_scale::log) == 0.5, boost::test_tools::tolerance(1e-12));
    BOOST_TEST(std::isnan(normalized(0.0, {1e-12, 1e-2}, value_scale::log)));
    // A range that reaches 0 has no logarithm.
    rq.placement = tf_placement::data_range;
    BOOST_CHECK_EXCEPTION(load_transfer_function(rq, {0, 7.375}), tvvr::error, [](const tvvr::error& e) {
        return names(e, "--scale log: the value range 0 .. 7.375 is not positive");
    });
    // A point at or below 0 of a preset-range map has no place either.
    const temp_file z(R"({"RGBPoints": [0, 0, 0, 0,  1e-6, 1, 1, 1]})");
    rq.preset_or_path = z.path.string();
    rq.placement = tf_placement::preset_range;
    BOOST_CHECK_EXCEPTION(load_transfer_function(rq, {1e-12, 1e-2}), tvvr::error,
                          [](const tvvr::error& e) { return names(e, "x value 0 is not above 0"); });
}

BOOST_AUTO_TEST_SUITE_END()
