// Reads the frames back with the PNG reader and writes the grid with the PNG writer.
#include "app/contact_sheet.hpp"

#include "common/error.hpp"
#include "common/image.hpp"
#include "output/frame.hpp"

namespace tvvr::app {

void write_contact_sheet(const std::vector<std::filesystem::path>& frames, const std::filesystem::path& out, int columns,
                         bool half) {
    if (frames.empty()) throw tvvr::error(out.string() + ": no frames for a contact sheet");
    const output::png_pixels first = output::read_png(frames.front());
    const int f = half ? 2 : 1;
    const int tw = first.width / f, th = first.height / f;
    const int cols = std::min<int>(columns, static_cast<int>(frames.size()));
    const int rows = (static_cast<int>(frames.size()) + cols - 1) / cols;
    tvvr::image sheet(tw * cols, th * rows);
    for (std::size_t i = 0; i < frames.size(); ++i) {
        const output::png_pixels p = i == 0 ? first : output::read_png(frames[i]);
        if (p.width != first.width || p.height != first.height)
            throw tvvr::error(frames[i].string() + ": not the size of the other frames");
        const int ox = static_cast<int>(i) % cols * tw, oy = static_cast<int>(i) / cols * th;
        for (int y = 0; y < th; ++y)
            for (int x = 0; x < tw; ++x) {
                float rgb[3] = {0, 0, 0};
                for (int dy = 0; dy < f; ++dy)  // a box filter when halving
                    for (int dx = 0; dx < f; ++dx)
                        for (int c = 0; c < 3; ++c)
                            rgb[c] += p.rgb[(static_cast<std::size_t>(y * f + dy) * static_cast<std::size_t>(p.width) +
                                             static_cast<std::size_t>(x * f + dx)) * 3 + static_cast<std::size_t>(c)];
                float* px = sheet.rgba.data() + (static_cast<std::size_t>(oy + y) * static_cast<std::size_t>(sheet.width) +
                                                 static_cast<std::size_t>(ox + x)) * 4;
                for (int c = 0; c < 3; ++c) px[c] = rgb[c] / (255.0f * static_cast<float>(f * f));
                px[3] = 1.0f;  // opaque: the frames were already composited over their background
            }
    }
    output::write_png(out, sheet, {0, 0, 0});
}

}  // namespace tvvr::app
