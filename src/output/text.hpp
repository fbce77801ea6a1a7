// Text for annotations: DejaVu Sans through FreeType, antialiased, blended into an RGB picture.
#pragma once

#include <array>
#include <memory>
#include <string_view>

#include "output/rgb_image.hpp"

namespace tvvr::output {

// The font file tvvr draws with (Debian's fonts-dejavu-core).
inline constexpr const char* font_path = "/usr/share/fonts/truetype/dejavu/DejaVuSans.ttf";

// One face at one pixel size, its printable ASCII glyphs rendered when it is made. Read-only
// after that: drawing calls no FreeType and allocates nothing, and threads may share a font.
class font {
public:
    // Throws tvvr::error naming the font file when it is missing or FreeType cannot read it. An
    // allocation of FreeType's that fails ends the process through the last net (one line, "not
    // enough memory for the annotation font (FreeType)", exit 1): FreeType 2.12 loses or
    // crashes on such failures (text.cpp).
    explicit font(int pixel_size);
    ~font();
    font(const font&) = delete;
    font& operator=(const font&) = delete;

    int pixel_size() const { return size_; }
    int ascent() const;   // pixels above the baseline
    int descent() const;  // pixels below the baseline (positive)
    // The advance width of `text` (ASCII; other bytes draw as '?').
    int width(std::string_view text) const;
    // Draws `text` with its baseline at y and its left edge at x; returns the x after it.
    int draw(rgb_image& img, int x, int baseline, std::string_view text, const std::array<unsigned char, 3>& colour) const;

private:
    struct impl;
    std::unique_ptr<impl> impl_;
    int size_;
};

}  // namespace tvvr::output
