// Colour maps as ParaView applies them: rescaling to the data range, midpoint and sharpness,
// colour spaces, NaN colour, several maps in one file. The expected numbers were computed with
// VTK 9.1's vtkPiecewiseFunction and vtkColorTransferFunction (python3-vtk9) on the same points.
#include <boost/test/unit_test.hpp>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <unistd.h>

#include "common/error.hpp"
#include "render/transfer_function.hpp"

using namespace tvvr;
using namespace tvvr::render;
namespace tt = boost::test_tools;

namespace {

struct temp_file {
    std::filesystem::path path;
    explicit temp_file(const std::string& text) {
        path = std::filesystem::temp_directory_path() / ("tvvr-pv-" + std::to_string(::getpid()) + "-" + std::to_string(counter++) + ".json");
        std::ofstream(path) << text;
    }
    ~temp_file() { std::filesystem::remove(path); }
    static inline int counter = 0;
};

bool names(const tvvr::error& e, const std::string& what) { return std::string(e.what()).find(what) != std::string::npos; }

tf_request request(const std::string& what, tf_placement p = tf_placement::data_range) {
    tf_request r;
    r.preset_or_path = what;
    r.placement = p;
    return r;
}

}  // namespace

BOOST_AUTO_TEST_SUITE(paraview_semantics)

BOOST_AUTO_TEST_CASE(a_map_on_0_1_applied_to_data_on_0_10_equals_the_same_map_written_on_0_10) {
    const temp_file unit(R"({"RGBPoints": [0, 0, 0, 1,  0.25, 0, 1, 0,  1, 1, 0, 0], "Points": [0, 0, 0.5, 0,  0.5, 0.3, 0.4, 0.2,  1, 0.9, 0.5, 0]})");
    const temp_file ten(R"({"RGBPoints": [0, 0, 0, 1,  2.5, 0, 1, 0,  10, 1, 0, 0], "Points": [0, 0, 0.5, 0,  5, 0.3, 0.4, 0.2,  10, 0.9, 0.5, 0]})");
    const auto a = load_transfer_function(request(unit.path.string()), {0, 10});
    const auto b = load_transfer_function(request(ten.path.string(), tf_placement::preset_range), {0, 10});
    const auto c = load_transfer_function(request(ten.path.string()), {0, 10});
    for (double s = 0; s <= 1.0; s += 1.0 / 64)
        for (int i = 0; i < 4; ++i) {
            BOOST_TEST(a.evaluate(s)[static_cast<std::size_t>(i)] == b.evaluate(s)[static_cast<std::size_t>(i)], tt::tolerance(1e-12));
            BOOST_TEST(a.evaluate(s)[static_cast<std::size_t>(i)] == c.evaluate(s)[static_cast<std::size_t>(i)], tt::tolerance(1e-12));
        }
    // Kept as data values, the [0, 1] map squeezes into the bottom tenth of [0, 10].
    const auto squeezed = load_transfer_function(request(unit.path.string(), tf_placement::preset_range), {0, 10});
    BOOST_TEST(squeezed.evaluate(0.1)[0] == 1.0);
    BOOST_TEST(squeezed.evaluate(0.5)[0] == 1.0);
    BOOST_TEST(a.evaluate(0.5)[0] < 1.0);
}

BOOST_AUTO_TEST_CASE(a_preset_whose_own_range_is_minus_1_to_1_is_rescaled_to_the_data) {
    // ParaView's Jet is written on [-1, 1]; on any data range it spans the whole range.
    const auto jet = load_transfer_function(request("Jet"), {100, 200});
    const std::array<std::array<double, 3>, 4> vtk{{{0.0, 0.0, 0.9562503937503937},
                                                     {0.0, 0.7437497169924616, 1.0},
                                                     {0.53125, 1.0, 0.46875},
                                                     {1.0, 0.40562510705067756, 0.0}}};
    const double at[] = {0.1, 0.3, 0.5, 0.77};
    for (std::size_t k = 0; k < 4; ++k)
        for (std::size_t i = 0; i < 3; ++i) BOOST_TEST(jet.evaluate(at[k])[i] == vtk[k][i], tt::tolerance(1e-9));
}

BOOST_AUTO_TEST_CASE(midpoint_and_sharpness_follow_vtk_piecewise_function) {
    const opacity_point a{0, 0.1, 0.3, 0.5}, b{1, 0.9, 0.5, 0.0};
    const std::pair<double, double> vtk[] = {{0.1, 0.10027491266730605}, {0.25, 0.19687048809560062}, {0.3, 0.5},
                                             {0.5, 0.8683806233503453}, {0.7, 0.8987492256358378}, {0.9, 0.8999983000063754}};
    for (const auto& [x, v] : vtk) BOOST_TEST(piecewise_opacity(a, b, x) == v, tt::tolerance(1e-12));
    // Sharpness 0: linear on each side of the midpoint, through the mean at the midpoint.
    const opacity_point c{0, 0.0, 0.25, 0.0}, d{1, 1.0, 0.5, 0.0};
    BOOST_TEST(piecewise_opacity(c, d, 0.1) == 0.2, tt::tolerance(1e-12));
    BOOST_TEST(piecewise_opacity(c, d, 0.25) == 0.5, tt::tolerance(1e-12));
    BOOST_TEST(piecewise_opacity(c, d, 0.5) == 2.0 / 3.0, tt::tolerance(1e-12));
    // Sharpness 1: a step at the midpoint.
    const opacity_point e{0, 0.2, 0.6, 1.0}, f{1, 0.8, 0.5, 0.0};
    BOOST_TEST(piecewise_opacity(e, f, 0.59) == 0.2);
    BOOST_TEST(piecewise_opacity(e, f, 0.61) == 0.8);
}

BOOST_AUTO_TEST_CASE(colour_spaces_interpolate_as_vtk_does) {
    const rgb a{0.9, 0.1, 0.1}, b{0.2, 0.3, 0.9};
    struct expect {
        colour_space space;
        double s;
        rgb v;
    };
    const expect cases[] = {
        {colour_space::hsv, 0.3, {0.9, 0.13000000000000003, 0.6250000000000003}},
        {colour_space::hsv, 0.6, {0.6885714285714288, 0.16000000000000006, 0.9000000000000001}},
        {colour_space::lab, 0.3, {0.8039957504972001, 0.17647872313753646, 0.35112135714504955}},
        {colour_space::lab, 0.6, {0.6653346350612859, 0.23216505958892908, 0.5805400836439252}},
        {colour_space::diverging, 0.3, {1.0, 0.67072838754691, 0.600648518164944}},
        {colour_space::diverging, 0.6, {0.8188986630478384, 0.8463985658397732, 1.0}},
        {colour_space::step, 0.3, b},
    };
    for (const auto& c : cases) {
        const rgb v = interpolate(c.space, a, b, c.s);
        for (std::size_t i = 0; i < 3; ++i) BOOST_TEST(v[i] == c.v[i], tt::tolerance(1e-3) << colour_space_name(c.space) << " s=" << c.s);
    }
}

BOOST_AUTO_TEST_CASE(paraview_presets_match_vtk_in_their_own_colour_spaces) {
    // Cool to Warm is Diverging, Viridis is Lab: evaluated at fractions of the data range.
    const auto cw = load_transfer_function(request("Cool to Warm"), {-5, 5});
    BOOST_TEST((cw.space == colour_space::diverging));
    const rgb cw_vtk[] = {{0.35195725039101133, 0.4684197150115413, 0.8902509743954675},
                          {0.6224463172018571, 0.7461977753636068, 0.9991423518812287},
                          {0.865005711641845, 0.8650207188400469, 0.8650060758052455},
                          {0.9497461601998857, 0.5706406937494887, 0.45112934966415846}};
    const auto vir = load_transfer_function(request("Viridis (matplotlib)"), {0, 1});
    const rgb vir_vtk[] = {{0.28246914035499904, 0.14343046254897482, 0.4595137983065091},
                           {0.20585688077326608, 0.37375749821665744, 0.5533275355825903},
                           {0.12818966708597623, 0.5651153882092884, 0.5508972134480347},
                           {0.40714252051710526, 0.8012587931225185, 0.36072209860883275}};
    const double at[] = {0.1, 0.3, 0.5, 0.77};
    for (std::size_t k = 0; k < 4; ++k)
        for (std::size_t i = 0; i < 3; ++i) {
            BOOST_TEST(cw.evaluate(at[k])[i] == cw_vtk[k][i], tt::tolerance(2e-3));
            BOOST_TEST(vir.evaluate(at[k])[i] == vir_vtk[k][i], tt::tolerance(2e-3));
        }
}

BOOST_AUTO_TEST_CASE(the_issue_presets_exist_under_paraview_names_with_a_clear_low_end) {
    const auto names = preset_names();
    for (const char* n : {"Cool to Warm", "Viridis (matplotlib)", "Inferno (matplotlib)", "Plasma (matplotlib)", "Jet",
                          "Rainbow Uniform", "Black-Body Radiation", "Grayscale", "X Ray"}) {
        BOOST_TEST((std::find(names.begin(), names.end(), n) != names.end()), n);
        const auto tf = load_transfer_function(request(n), {3, 7});
        BOOST_TEST(tf.evaluate(0.0)[3] == 0.0, n);                       // the default ramp starts clear
        BOOST_TEST(tf.evaluate(1.0)[3] == 0.2, tt::tolerance(1e-12) << n);  // and ends at 0.2
    }
    // ParaView 5.10's newer names find the same maps.
    BOOST_TEST(load_transfer_function(request("Viridis"), {0, 1}).name == "Viridis (matplotlib)");
}

BOOST_AUTO_TEST_CASE(nan_colour_becomes_the_tables_nan_entry_and_opacity_scale_scales_every_opacity) {
    const temp_file f(R"({"RGBPoints": [0, 1, 1, 1, 1, 1, 1, 1], "Points": [0, 0.5, 0.5, 0, 1, 0.5, 0.5, 0],
                          "NanColor": [1, 1, 0], "NanOpacity": 0.5})");
    tf_request r = request(f.path.string());
    r.opacity_scale = 0.5;
    const auto tf = load_transfer_function(r, {0, 1});
    BOOST_TEST_REQUIRE(tf.nan_color.has_value());
    BOOST_TEST(tf.evaluate(0.5)[3] == 0.25, tt::tolerance(1e-12));
    const tf_table t = make_table(tf, 1.0, 16);
    BOOST_TEST(t.nan_entry[3] == 0.25f);
    BOOST_TEST(t.nan_entry[0] == 0.25f);  // yellow, premultiplied
    BOOST_TEST(t.nan_entry[2] == 0.0f);
    // Without NanColor, NaN samples stay clear.
    BOOST_TEST(make_table(load_transfer_function("vorticity", {0, 1}), 1.0, 16).nan_entry[3] == 0.0f);
}

BOOST_AUTO_TEST_CASE(a_file_with_several_maps_needs_tf_name_and_unknown_spaces_are_refused_by_name) {
    const temp_file f(R"([{"Name": "a", "RGBPoints": [0, 0, 0, 0, 1, 1, 1, 1]}, {"Name": "b", "RGBPoints": [0, 1, 0, 0, 1, 1, 0, 0]}])");
    BOOST_CHECK_EXCEPTION(load_transfer_function(request(f.path.string()), {0, 1}), tvvr::error,
                          [&](const tvvr::error& e) { return names(e, f.path.string()) && names(e, "--tf-name") && names(e, "\"b\""); });
    tf_request r = request(f.path.string());
    r.name = "b";
    BOOST_TEST(load_transfer_function(r, {0, 1}).evaluate(0.5)[0] == 1.0);
    r.name = "c";
    BOOST_CHECK_EXCEPTION(load_transfer_function(r, {0, 1}), tvvr::error, [](const tvvr::error& e) { return names(e, "no colour map named \"c\""); });
    const temp_file g(R"({"ColorSpace": "Lab/CIEDE2000", "RGBPoints": [0, 0, 0, 0, 1, 1, 1, 1]})");
    BOOST_CHECK_EXCEPTION(load_transfer_function(request(g.path.string()), {0, 1}), tvvr::error,
                          [](const tvvr::error& e) { return names(e, "\"Lab/CIEDE2000\" is not supported"); });
    const temp_file h(R"({"RGBPoints": [0, 0, 0, 0, 1, 1, 1, 1], "Points": [0, 0, 1.5, 0, 1, 1, 0.5, 0]})");
    BOOST_CHECK_EXCEPTION(load_transfer_function(request(h.path.string()), {0, 1}), tvvr::error,
                          [](const tvvr::error& e) { return names(e, "midpoint 1.5"); });
}

BOOST_AUTO_TEST_SUITE_END()
