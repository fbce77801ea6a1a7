// Annotations drawn into 8-bit frames: text through FreeType, the legend's colours, the outline
// where the camera projects the volume's corners; and EXR pixels untouched by any of it.
#include <boost/test/unit_test.hpp>

#include <cmath>

#include "output/annotate.hpp"
#include "output/frame.hpp"
#include "render/camera.hpp"
#include "render/transfer_function.hpp"
#include "support/temp_dir.hpp"

using namespace tvvr;
using namespace tvvr::output;

namespace {

std::vector<std::array<double, 4>> legend_of(const render::transfer_function& tf) {
    std::vector<std::array<double, 4>> v(256);
    for (std::size_t i = 0; i < v.size(); ++i) v[i] = tf.evaluate(static_cast<double>(i) / 255.0);
    return v;
}

view view_of(const render::camera& c) {
    view v;
    v.ortho = c.ortho;
    v.eye = c.eye;
    v.corner = c.corner;
    v.pixel_dx = c.pixel_dx;
    v.pixel_dy = c.pixel_dy;
    v.forward = c.forward;
    v.spacing = c.spacing;
    v.dims = {c.dims.x, c.dims.y, c.dims.z};
    return v;
}

int differing(const rgb_image& a, const rgb_image& b, int x0, int y0, int x1, int y1) {
    int n = 0;
    for (int y = y0; y < y1; ++y)
        for (int x = x0; x < x1; ++x)
            for (int c = 0; c < 3; ++c) n += a.at(x, y)[c] != b.at(x, y)[c] ? 1 : 0;
    return n;
}

}  // namespace

BOOST_AUTO_TEST_SUITE(annotate)

BOOST_AUTO_TEST_CASE(text_is_antialiased_and_as_wide_as_freetype_says) {
    const font f(20);
    rgb_image img(200, 40);
    const int end = f.draw(img, 10, 30, "t = 12.50", {255, 255, 255});
    BOOST_TEST(end - 10 == f.width("t = 12.50"));
    int full = 0, partial = 0, right_of_end = 0;
    for (int y = 0; y < 40; ++y)
        for (int x = 0; x < 200; ++x) {
            const int v = img.at(x, y)[0];
            full += v == 255;
            partial += v > 0 && v < 255;
            right_of_end += x > end + 2 && v > 0;
        }
    BOOST_TEST(full > 20);
    BOOST_TEST(partial > 20);  // antialiased edges, not a bitmap font
    BOOST_TEST(right_of_end == 0);
}

BOOST_AUTO_TEST_CASE(the_legend_bar_shows_the_colour_maps_ends_at_its_top_and_bottom) {
    const auto tf = render::load_transfer_function("Cool to Warm", {0, 10});
    annotation_set only_legend;
    only_legend.time = false;
    const annotator a(only_legend, legend_of(tf), {0, 10}, "pressure", {0, 0, 0}, 256, 256);
    rgb_image img(256, 256);
    a.draw(img, {});
    const annotation_layout l = layout_for(256, 256);
    const auto* top = img.at(l.bar_x + l.bar_w / 2, l.bar_y + 1);
    const auto* bottom = img.at(l.bar_x + l.bar_w / 2, l.bar_y + l.bar_h - 2);
    BOOST_TEST(top[0] > top[2]);        // warm red at the high end
    BOOST_TEST(bottom[2] > bottom[0]);  // cool blue at the low end
    // Tick labels right of the bar and the variable name above it.
    const rgb_image blank(256, 256);
    BOOST_TEST(differing(img, blank, l.bar_x + l.bar_w + 2, l.bar_y, 256, l.bar_y + l.bar_h) > 50);
    BOOST_TEST(differing(img, blank, l.bar_x - 30, 0, 256, l.bar_y - 2) > 20);
    // Nothing on the left half, where the time label is off.
    BOOST_TEST(differing(img, blank, 0, 0, 100, 256) == 0);
}

BOOST_AUTO_TEST_CASE(a_per_step_range_puts_its_own_ticks_and_says_per_step_range_below_the_bar) {
    const auto tf = render::load_transfer_function("Cool to Warm", {0, 10});
    annotation_set only_legend;
    only_legend.time = false;
    const annotator a(only_legend, legend_of(tf), {0, 10}, "pressure", {0, 0, 0}, 256, 256);
    const annotation_layout l = layout_for(256, 256);
    rgb_image run(256, 256), own(256, 256), same(256, 256);
    a.draw(run, {});
    frame_label label;
    label.own_range = value_range{0, 10};  // the same numbers, but the step's own
    a.draw(same, label);
    label.own_range = value_range{-3, 0.5};
    a.draw(own, label);
    // The ticks change with the step's range; the bar's colours do not (the map spans any range).
    BOOST_TEST(differing(run, own, l.bar_x + l.bar_w + 2, l.bar_y, 256, l.bar_y + l.bar_h) > 20);
    BOOST_TEST(differing(run, own, l.bar_x, l.bar_y, l.bar_x + l.bar_w, l.bar_y + l.bar_h) == 0);
    // The note below the bar, there only for a per-step range.
    BOOST_TEST(differing(run, same, 0, l.bar_y + l.bar_h + 2, 256, 256) > 20);
    BOOST_TEST(differing(run, same, 0, 0, 256, l.bar_y + l.bar_h + 1) == 0);
}

BOOST_AUTO_TEST_CASE(the_outline_passes_through_the_projected_corners_of_the_volume) {
    tvvr::camera_params p;
    p.width = p.height = 128;
    const render::camera rcam = render::make_camera(p, {16, 16, 16}, {1, 1, 1}, 0);
    const view cam = view_of(rcam);
    annotation_set outline_only;
    outline_only.time = outline_only.legend = false;
    outline_only.outline = true;
    const annotator a(outline_only, legend_of(render::load_transfer_function("vorticity", {0, 1})), {0, 1}, "", {0, 0, 0}, 128, 128);
    rgb_image img(128, 128);
    frame_label label;
    label.camera = &cam;
    a.draw(img, label);
    for (int i = 0; i < 8; ++i) {
        const vec3 q{(i & 1) ? 15.0 : 0.0, (i & 2) ? 15.0 : 0.0, (i & 4) ? 15.0 : 0.0};
        const auto px = project(cam, q);
        BOOST_TEST_REQUIRE(px.has_value());
        const int x = static_cast<int>(std::floor((*px)[0])), y = static_cast<int>(std::floor((*px)[1]));
        BOOST_TEST(img.at(x, y)[0] > 60, "corner " << i << " at " << x << "," << y);
    }
    // The projection agrees with the ray caster's rays: the ray through a pixel hits what projects there.
    const render::ray r = rcam.ray_through(40, 70);
    const vec3 q{r.origin[0] + 30 * r.dir[0], r.origin[1] + 30 * r.dir[1], r.origin[2] + 30 * r.dir[2]};
    const auto px = project(cam, q);
    BOOST_TEST((*px)[0] == 40.5, boost::test_tools::tolerance(1e-9));
    BOOST_TEST((*px)[1] == 70.5, boost::test_tools::tolerance(1e-9));
}

BOOST_AUTO_TEST_CASE(exr_frames_are_identical_with_and_without_annotations) {
    // Annotations draw on the 8-bit picture only; the EXR of a frame is the same bytes of pixels.
    test::temp_dir dir;
    tvvr::image frame(32, 32);
    for (std::size_t i = 0; i < frame.rgba.size(); ++i) frame.rgba[i] = static_cast<float>(i % 7) / 14.0f;
    for (std::size_t i = 3; i < frame.rgba.size(); i += 4) frame.rgba[i] = 0.5f;
    frame_attributes plain, annotated;
    annotated.time = 12.5;
    annotated.time_label = "t = 12.50";
    annotated.transfer_function = "Cool to Warm";
    annotated.range_lo = -1;
    annotated.range_hi = 3;
    annotated.title = "run 7";
    write_exr(dir / "plain.exr", frame, plain);
    // What the frame writer does for PNG and movie frames, on its own copy.
    rgb_image picture = over_background(frame, {0, 0, 0});
    annotator(annotation_set{}, legend_of(render::load_transfer_function("Cool to Warm", {-1, 3})), {-1, 3}, "v", {0, 0, 0}, 32, 32).draw(picture, {});
    write_exr(dir / "annotated.exr", frame, annotated);
    const auto a = read_exr(dir / "plain.exr"), b = read_exr(dir / "annotated.exr");
    BOOST_TEST(a.image.rgba == b.image.rgba, boost::test_tools::per_element());
    BOOST_TEST(b.attributes.time_label == "t = 12.50");
    BOOST_TEST(b.attributes.time.value_or(0) == 12.5);
    BOOST_TEST(b.attributes.transfer_function == "Cool to Warm");
    BOOST_TEST(b.attributes.range_lo == -1);
    BOOST_TEST(b.attributes.range_hi == 3);
    BOOST_TEST(b.attributes.title == "run 7");
    BOOST_TEST(!a.attributes.time.has_value());
}

BOOST_AUTO_TEST_CASE(on_the_log_scale_the_legend_ticks_move_to_the_decades_and_the_caption_can_be_replaced) {
    const value_range range{1e-11, 1e-2};
    const auto tf = render::load_transfer_function("Cool to Warm", range);
    annotation_set only_legend;
    only_legend.time = false;
    const annotation_layout l = layout_for(256, 256);
    const annotator lin(only_legend, legend_of(tf), range, "Y_OH", {0, 0, 0}, 256, 256);
    const annotator log(only_legend, legend_of(tf), range, "Y_OH", {0, 0, 0}, 256, 256, true);
    rgb_image a(256, 256), b(256, 256);
    lin.draw(a, {});
    log.draw(b, {});
    // The bar (the map's colours over its rows) is the same; the ticks and their labels are not.
    BOOST_TEST(differing(a, b, l.bar_x, l.bar_y, l.bar_x + l.bar_w, l.bar_y + l.bar_h) == 0);
    BOOST_TEST(differing(a, b, l.bar_x + l.bar_w + 1, l.bar_y - 2, 256, l.bar_y + l.bar_h + 2) > 50);
    // The bottom row is 1e-11, a decade: a tick there on the log scale; the linear scale's lowest
    // tick is 0.002, a fifth of the way up.
    const int tick_x = l.bar_x + l.bar_w + 2;
    auto tick_near = [&](const rgb_image& img, int row) {
        int n = 0;
        for (int y = row - 1; y <= row + 1; ++y) n += img.at(tick_x, y)[0] > 0 ? 1 : 0;
        return n > 0;
    };
    const int bottom = l.bar_y + l.bar_h - 1;
    BOOST_TEST(tick_near(b, bottom));
    BOOST_TEST(!tick_near(a, bottom));
    const int fifth = legend_row(0.002, range.lo, range.hi, l.bar_y, l.bar_h);
    BOOST_TEST(tick_near(a, fifth));
    // --legend-title replaces the caption above the bar, and only that.
    annotation_set titled = only_legend;
    titled.legend_title = "OH mass fraction";
    const annotator t(titled, legend_of(tf), range, "Y_OH", {0, 0, 0}, 256, 256, true);
    rgb_image c(256, 256);
    t.draw(c, {});
    BOOST_TEST(differing(b, c, 0, 0, 256, l.bar_y - 2) > 20);
    BOOST_TEST(differing(b, c, 0, l.bar_y, 256, 256) == 0);
}

BOOST_AUTO_TEST_SUITE_END()
