// FreeType glyph rendering: 8-bit coverage bitmaps blended as alpha, advances with kerning.
#include "output/text.hpp"

#include <ft2build.h>
#include FT_FREETYPE_H

#include <string>

#include "common/error.hpp"

namespace tvvr::output {

struct font::impl {
    FT_Library lib = nullptr;
    FT_Face face = nullptr;
    ~impl() {
        if (face) FT_Done_Face(face);
        if (lib) FT_Done_FreeType(lib);
    }
};

namespace {
char printable(char c) { return c >= 32 && c < 127 ? c : '?'; }
}  // namespace

font::font(int pixel_size) : impl_(std::make_unique<impl>()), size_(pixel_size) {
    if (pixel_size < 1) throw error("font size must be at least 1 pixel");
    if (FT_Init_FreeType(&impl_->lib) != 0) throw error("FreeType cannot start");
    if (FT_New_Face(impl_->lib, font_path, 0, &impl_->face) != 0)
        throw error(std::string(font_path) + ": cannot load the annotation font (install fonts-dejavu-core, or use --annotate none)");
    FT_Set_Pixel_Sizes(impl_->face, 0, static_cast<FT_UInt>(pixel_size));
}

font::~font() = default;

int font::ascent() const { return static_cast<int>(impl_->face->size->metrics.ascender >> 6); }
int font::descent() const { return static_cast<int>(-(impl_->face->size->metrics.descender >> 6)); }

int font::width(std::string_view text) const {
    FT_Face f = impl_->face;
    long pen = 0;
    FT_UInt prev = 0;
    for (char c : text) {
        const FT_UInt g = FT_Get_Char_Index(f, static_cast<unsigned char>(printable(c)));
        if (prev && g && FT_HAS_KERNING(f)) {
            FT_Vector k;
            FT_Get_Kerning(f, prev, g, FT_KERNING_DEFAULT, &k);
            pen += k.x;
        }
        if (FT_Load_Glyph(f, g, FT_LOAD_DEFAULT) == 0) pen += f->glyph->advance.x;
        prev = g;
    }
    return static_cast<int>((pen + 32) >> 6);
}

int font::draw(rgb_image& img, int x, int baseline, std::string_view text, const std::array<unsigned char, 3>& colour) const {
    FT_Face f = impl_->face;
    long pen = static_cast<long>(x) << 6;
    FT_UInt prev = 0;
    for (char c : text) {
        const FT_UInt g = FT_Get_Char_Index(f, static_cast<unsigned char>(printable(c)));
        if (prev && g && FT_HAS_KERNING(f)) {
            FT_Vector k;
            FT_Get_Kerning(f, prev, g, FT_KERNING_DEFAULT, &k);
            pen += k.x;
        }
        prev = g;
        if (FT_Load_Glyph(f, g, FT_LOAD_RENDER) != 0) continue;  // antialiased 8-bit coverage
        const FT_GlyphSlot s = f->glyph;
        const FT_Bitmap& bm = s->bitmap;
        const int gx = static_cast<int>(pen >> 6) + s->bitmap_left, gy = baseline - s->bitmap_top;
        for (unsigned row = 0; row < bm.rows; ++row)
            for (unsigned col = 0; col < bm.width; ++col) {
                const unsigned char cov = bm.buffer[static_cast<std::ptrdiff_t>(row) * bm.pitch + col];
                if (cov) img.blend(gx + static_cast<int>(col), gy + static_cast<int>(row), colour, cov / 255.0f);
            }
        pen += s->advance.x;
    }
    return static_cast<int>(pen >> 6);
}

}  // namespace tvvr::output
