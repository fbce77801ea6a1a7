// Reads the frames back (PNG, or EXR over the background), tiles them, labels each tile with
// the annotation font, and writes the grid with the PNG writer.
#include "app/contact_sheet.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>

#include "common/error.hpp"
#include "output/annotate.hpp"
#include "output/frame.hpp"
#include "output/layout.hpp"
#include "output/text.hpp"

namespace tvvr::app {
namespace {

output::rgb_image read_frame(const std::filesystem::path& p, std::array<float, 3> background) {
    if (p.extension() == ".exr") return output::over_background(output::read_exr(p).image, background);
    return output::read_png(p);
}

}  // namespace

void write_contact_sheet(const std::vector<std::filesystem::path>& frames, const std::vector<std::string>& labels,
                         const std::filesystem::path& out, int columns, bool half, std::array<float, 3> background) {
    if (frames.empty()) throw tvvr::error(out.string() + ": no frames for a contact sheet");
    const output::rgb_image first = read_frame(frames.front(), background);
    const int f = half ? 2 : 1;
    const int tw = first.width / f, th = first.height / f;
    const int cols = std::min<int>(columns, static_cast<int>(frames.size()));
    const int rows = (static_cast<int>(frames.size()) + cols - 1) / cols;
    output::rgb_image sheet(tw * cols, th * rows);
    const output::font label_font(std::max(9, std::min(tw, th) / 14));
    const auto ink = output::annotator::ink_for(background);
    for (std::size_t i = 0; i < frames.size(); ++i) {
        const output::rgb_image p = i == 0 ? first : read_frame(frames[i], background);
        if (p.width != first.width || p.height != first.height)
            throw tvvr::error(frames[i].string() + ": not the size of the other frames");
        const int ox = static_cast<int>(i) % cols * tw, oy = static_cast<int>(i) / cols * th;
        for (int y = 0; y < th; ++y)
            for (int x = 0; x < tw; ++x) {
                int rgb[3] = {0, 0, 0};
                for (int dy = 0; dy < f; ++dy)  // a box filter when halving
                    for (int dx = 0; dx < f; ++dx)
                        for (int c = 0; c < 3; ++c) rgb[c] += p.at(x * f + dx, y * f + dy)[c];
                unsigned char* px = sheet.at(ox + x, oy + y);
                for (int c = 0; c < 3; ++c) px[c] = static_cast<unsigned char>((rgb[c] + f * f / 2) / (f * f));
            }
        if (i < labels.size()) {
            const int pad = std::max(2, label_font.pixel_size() / 3);
            label_font.draw(sheet, ox + pad, oy + pad + label_font.ascent(), labels[i], ink);
        }
    }
    output::write_png(out, sheet);
}

std::vector<int> sheet_frames(int frames, int n) {
    std::vector<int> out;
    if (n >= frames) {
        for (int i = 0; i < frames; ++i) out.push_back(i);
        return out;
    }
    for (int i = 0; i < n; ++i)
        out.push_back(n == 1 ? 0 : static_cast<int>(std::lround(static_cast<double>(i) * (frames - 1) / (n - 1))));
    return out;
}

void write_run_contact_sheet(const pipeline::run_plan& plan, const std::filesystem::path& out, int n) {
    const bool exr = plan.output.format == pipeline::frame_format::exr || plan.output.format == pipeline::frame_format::both;
    const int total = plan.line.size();
    const bool frames_are_steps = total == static_cast<int>(plan.line.steps.size());
    std::vector<std::filesystem::path> files;
    std::vector<std::string> labels;
    for (int f : sheet_frames(total, n)) {
        const pipeline::frame_point& p = plan.line.frames[static_cast<std::size_t>(f)];
        files.push_back(plan.output.out_dir / output::frame_name(f, exr ? output::format::exr : output::format::png));
        if (plan.line.physical_times) {
            labels.push_back(output::time_label(plan.output.time_axis, p.time, p.step0, plan.input->size()));
        } else if (frames_are_steps) {
            labels.push_back(output::time_label(std::nullopt, p.step0, plan.input->size()));
        } else {
            labels.push_back("frame " + std::to_string(f + 1) + " / " + std::to_string(total));
        }
    }
    const int tiles = static_cast<int>(files.size());
    const int columns = static_cast<int>(std::ceil(std::sqrt(static_cast<double>(tiles))));
    write_contact_sheet(files, labels, out, columns, tiles > 8, plan.output.background);
}

}  // namespace tvvr::app
