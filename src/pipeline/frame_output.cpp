// The frame writer's work: EXR, annotated PNG, and the movie's reorder buffer.
#include "pipeline/frame_output.hpp"

#include "common/error.hpp"
#include "output/layout.hpp"

namespace tvvr::pipeline {
namespace {

output::view view_of(const render::camera& c) {
    output::view v;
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

// The transfer function as the legend draws it: 256 straight RGBA samples over the range.
std::vector<std::array<double, 4>> legend_of(const render::transfer_function& tf) {
    std::vector<std::array<double, 4>> v(256);
    for (std::size_t i = 0; i < v.size(); ++i) v[i] = tf.evaluate(static_cast<double>(i) / static_cast<double>(v.size() - 1));
    return v;
}

}  // namespace

frame_output::frame_output(const run_plan& plan) : plan_(plan) {
    const run_plan& o = plan;
    const bool pictures = o.output.write_frames && (o.output.format == frame_format::png || o.output.format == frame_format::both || !o.output.movie.empty());
    if (pictures && o.output.annotations.any())
        annotator_ = std::make_unique<output::annotator>(o.output.annotations, legend_of(plan.view.tf), plan.range.range, o.output.variable, o.output.background, o.view.camera.width,
                                                         o.view.camera.height, plan.view.tf.scale == render::value_scale::log);
    if (o.output.write_frames && !o.output.movie.empty() && !o.output.movie_from_files()) movie_ = std::make_unique<output::movie_writer>(o.output.movie, o.view.camera.width, o.view.camera.height, o.output.movie_settings);
}

void frame_output::write(const frame_view& v, const tvvr::image& img) {
    const run_plan& o = plan_;
    const int frame = v.frame;
    const int number = v.point.number;
    const int step = v.point.nearest_step();  // what the labels name: the step the frame shows most of
    const int steps = plan_.input->size();
    // The frame's own time on a timeline of physical times (a frame between steps has its own).
    const std::optional<double> time =
        plan_.line.physical_times ? std::optional<double>(v.point.time) : v.point.blends() ? std::nullopt : plan_.input->time_of(step);
    const value_range range = v.range;
    const bool per_step = plan_.range.mode == range_mode::per_step;
    const output::view cam = view_of(v.camera);
    if (o.output.format == frame_format::exr || o.output.format == frame_format::both) {
        output::frame_attributes attrs;
        attrs.time_step = step;
        attrs.frame_index = number;
        attrs.camera = v.params;
        attrs.source_file = plan_.input->steps[static_cast<std::size_t>(step)].source.string();
        attrs.time = time;
        attrs.time_label = output::time_label(plan_.output.time_axis, time, step, steps);
        attrs.transfer_function = v.tf.name;
        attrs.range_lo = range.lo;
        attrs.range_hi = range.hi;
        attrs.range_per_step = per_step;
        attrs.title = o.output.annotations.title;
        output::write_exr(o.output.out_dir / output::frame_name(number, output::format::exr), img, attrs);
    }
    const bool png = o.output.format == frame_format::png || o.output.format == frame_format::both;
    if (!png && !movie_) return;
    output::rgb_image picture = output::over_background(img, o.output.background);
    if (annotator_) {
        output::frame_label label;
        label.step = step;
        label.steps = steps;
        label.time = time;
        label.camera = &cam;
        label.axis = &plan_.output.time_axis;
        if (per_step) label.own_range = range;
        std::vector<std::array<double, 4>> legend;
        if (!plan_.view.tf_keys.empty() || !plan_.view.opacity_keys.empty()) {  // the path changes the map
            legend = legend_of(v.tf);
            label.legend = &legend;
        }
        annotator_->draw(picture, label);
    }
    if (png) output::write_png(o.output.out_dir / output::frame_name(number, output::format::png), picture);
    if (movie_) {
        pending_.emplace(frame, std::move(picture));
        feed_movie();
    }
}

void frame_output::skip(int frame) {
    if (!movie_) return;
    pending_.emplace(frame, std::nullopt);
    feed_movie();
}

void frame_output::feed_movie() {
    for (auto it = pending_.find(next_); it != pending_.end(); it = pending_.find(next_)) {
        if (it->second) movie_->add(*it->second);
        pending_.erase(it);
        ++next_;
    }
}

void frame_output::finish() {
    if (movie_) movie_->finish();
}

int write_movie_from_frames(const run_plan& plan) {
    // Every file is checked before the movie is opened: a movie file appears only when whole.
    std::vector<std::filesystem::path> files;
    for (const frame_point& f : plan.line.frames) {
        files.push_back(plan.output.out_dir / output::frame_name(f.number, output::format::png));
        if (!output::is_valid_frame(files.back()))
            throw tvvr::error(files.back().string() + ": --movie with --resume: the frame is missing or unreadable, so the "
                              "movie is not written; run again with --resume");
    }
    output::movie_writer movie(plan.output.movie, plan.view.camera.width, plan.view.camera.height, plan.output.movie_settings);
    for (const auto& file : files) {
        const output::rgb_image picture = output::read_png(file);
        if (picture.width != plan.view.camera.width || picture.height != plan.view.camera.height)
            throw tvvr::error(file.string() + ": " + std::to_string(picture.width) + "x" + std::to_string(picture.height) +
                              ", not the run's --image " + std::to_string(plan.view.camera.width) + "x" +
                              std::to_string(plan.view.camera.height));
        movie.add(picture);
    }
    movie.finish();
    return movie.frames();
}

}  // namespace tvvr::pipeline
