// FreeType glyph rendering: 8-bit coverage bitmaps blended as alpha, advances with kerning.
//
// Every printable ASCII glyph is rendered once, when the font is made, and drawing only reads
// those bitmaps: FreeType is not called per frame. A FreeType call that ran out of memory
// mid-run (FT_Load_Glyph, error 64) left the face broken, and the next frame's text crashed
// inside FreeType (SIGSEGV, found by the allocation-failure sweeps of session 10). Now memory
// running out can only meet FreeType while the font is made, before any frame, and ends the run
// with one line naming the memory (below); the face is gone once the glyphs are cached.
//
// FreeType allocates through an FT_Memory of ours, and an allocation of FreeType's that fails
// ends the process through the last net (common/out_of_memory.hpp): one line, "not enough
// memory for the annotation font (FreeType)", exit 1. FreeType cannot be trusted with the
// failure (FreeType 2.12, session 11's sweep of every allocation of a font, one failing at a
// time): FT_Init_FreeType ignores a module it could not add, and a library without its
// rasteriser drew no text at all, exit 0 (PNG frames without their annotation); and an
// allocation failing in the TrueType interpreter's context (TT_New_Context, inside
// FT_Load_Glyph) crashed FreeType itself (SIGSEGV). The font is made before the first frame
// (frame_output, the contact sheet), so no frame of the run is in flight.
#include "output/text.hpp"

#include <ft2build.h>
#include FT_FREETYPE_H
#include FT_MODULE_H

#include <cstdlib>
#include <string>
#include <vector>

#include "common/error.hpp"
#include "common/out_of_memory.hpp"

namespace tvvr::output {

namespace {

constexpr int first_char = 32, last_char = 126, n_chars = last_char - first_char + 1;

char printable(char c) { return c >= first_char && c <= last_char ? c : '?'; }
int slot(char c) { return static_cast<unsigned char>(printable(c)) - first_char; }

// FreeType's library and face for the making of a font, and the memory they allocate from. With
// the allocator below, FreeType should never see a failed allocation, so its error 64 (out of
// memory) is not expected any more; the check stays as a guard (not seen in session 11's sweep of
// all 284 allocations): a call that says so may have left the library and face inconsistent,
// and they are then leaked, not handed back to FreeType (nothing calls them again).
struct freetype {
    FT_MemoryRec_ memory{};
    FT_Library lib = nullptr;
    FT_Face face = nullptr;
    bool broken = false;

    [[noreturn]] static void out_of_memory() { die_of_memory("not enough memory for the annotation font (FreeType)"); }
    freetype() {
        memory.alloc = [](FT_Memory, long size) -> void* {
            void* p = std::malloc(static_cast<std::size_t>(size));
            if (!p && size > 0) out_of_memory();
            return p;
        };
        memory.free = [](FT_Memory, void* block) { std::free(block); };
        memory.realloc = [](FT_Memory, long, long size, void* block) -> void* {
            void* p = std::realloc(block, static_cast<std::size_t>(size));
            if (!p && size > 0) out_of_memory();
            return p;
        };
    }
    freetype(const freetype&) = delete;
    freetype& operator=(const freetype&) = delete;
    ~freetype() {
        if (broken) return;
        if (face) FT_Done_Face(face);
        if (lib) FT_Done_Library(lib);  // not FT_Done_FreeType: it would free `memory` itself
    }
    // What FT_Init_FreeType does, with our memory.
    void start() {
        check(FT_New_Library(&memory, &lib), "FreeType cannot start");
        FT_Add_Default_Modules(lib);
        FT_Set_Default_Properties(lib);
    }
    // Throws when FreeType says it ran out of memory, and then marks the library broken.
    void check_out_of_memory(FT_Error e) {
        if (e != FT_Err_Out_Of_Memory) return;
        broken = true;
        throw error("not enough memory for the annotation font (FreeType)");
    }
    // Throws for an error of FreeType: running out of memory as such, others as `otherwise`.
    void check(FT_Error e, const std::string& otherwise) {
        check_out_of_memory(e);
        if (e != 0) throw error(otherwise);
    }
};

}  // namespace

struct font::impl {
    struct glyph {
        FT_UInt index = 0;        // 0: the face has no glyph for it
        bool measured = false;    // its advance for width() (loaded unrendered)
        long measure_advance = 0;  // 26.6
        bool drawn = false;       // its bitmap for draw() (loaded and rendered)
        long draw_advance = 0;     // 26.6
        int left = 0, top = 0;
        unsigned width = 0, rows = 0;
        std::vector<unsigned char> coverage;  // rows x width, 8-bit antialiased
    };
    glyph glyphs[n_chars];
    std::vector<long> kerning;  // n_chars^2, 26.6; empty when the face has none
    int ascent = 0, descent = 0;

    long kern(int a, int b) const {
        if (kerning.empty() || glyphs[a].index == 0 || glyphs[b].index == 0) return 0;
        return kerning[static_cast<std::size_t>(a) * n_chars + static_cast<std::size_t>(b)];
    }
};

font::font(int pixel_size) : impl_(std::make_unique<impl>()), size_(pixel_size) {
    if (pixel_size < 1) throw error("font size must be at least 1 pixel");
    freetype ft;
    ft.start();
    ft.check(FT_New_Face(ft.lib, font_path, 0, &ft.face),
             std::string(font_path) + ": cannot load the annotation font (install fonts-dejavu-core, or use --annotate none)");
    FT_Face f = ft.face;
    ft.check(FT_Set_Pixel_Sizes(f, 0, static_cast<FT_UInt>(pixel_size)),
             std::string(font_path) + ": cannot size the annotation font to " + std::to_string(pixel_size) + " pixels");
    impl_->ascent = static_cast<int>(f->size->metrics.ascender >> 6);
    impl_->descent = static_cast<int>(-(f->size->metrics.descender >> 6));
    // A glyph FreeType cannot load for another reason is left out, as it always was: no advance
    // in width(), nothing drawn and no advance in draw().
    auto loaded = [&](FT_UInt g, FT_Int32 flags) {
        const FT_Error e = FT_Load_Glyph(f, g, flags);
        ft.check_out_of_memory(e);
        return e == 0;
    };
    for (int i = 0; i < n_chars; ++i) {
        impl::glyph& gl = impl_->glyphs[i];
        gl.index = FT_Get_Char_Index(f, static_cast<FT_ULong>(first_char + i));
        if ((gl.measured = loaded(gl.index, FT_LOAD_DEFAULT))) gl.measure_advance = f->glyph->advance.x;
        if ((gl.drawn = loaded(gl.index, FT_LOAD_RENDER))) {
            const FT_GlyphSlot s = f->glyph;
            const FT_Bitmap& bm = s->bitmap;
            gl.draw_advance = s->advance.x;
            gl.left = s->bitmap_left;
            gl.top = s->bitmap_top;
            gl.width = bm.width;
            gl.rows = bm.rows;
            gl.coverage.resize(static_cast<std::size_t>(bm.width) * bm.rows);
            for (unsigned row = 0; row < bm.rows; ++row)
                for (unsigned col = 0; col < bm.width; ++col)
                    gl.coverage[static_cast<std::size_t>(row) * bm.width + col] =
                        bm.buffer[static_cast<std::ptrdiff_t>(row) * bm.pitch + col];
        }
    }
    if (FT_HAS_KERNING(f)) {
        impl_->kerning.assign(static_cast<std::size_t>(n_chars) * n_chars, 0);
        for (int a = 0; a < n_chars; ++a)
            for (int b = 0; b < n_chars; ++b) {
                const FT_UInt ga = impl_->glyphs[a].index, gb = impl_->glyphs[b].index;
                if (!ga || !gb) continue;
                FT_Vector k{0, 0};
                const FT_Error e = FT_Get_Kerning(f, ga, gb, FT_KERNING_DEFAULT, &k);
                ft.check_out_of_memory(e);
                if (e == 0) impl_->kerning[static_cast<std::size_t>(a) * n_chars + static_cast<std::size_t>(b)] = k.x;
            }
    }
}

font::~font() = default;

int font::ascent() const { return impl_->ascent; }
int font::descent() const { return impl_->descent; }

int font::width(std::string_view text) const {
    long pen = 0;
    int prev = -1;
    for (char c : text) {
        const int i = slot(c);
        if (prev >= 0) pen += impl_->kern(prev, i);
        const impl::glyph& g = impl_->glyphs[i];
        if (g.measured) pen += g.measure_advance;
        prev = i;
    }
    return static_cast<int>((pen + 32) >> 6);
}

int font::draw(rgb_image& img, int x, int baseline, std::string_view text, const std::array<unsigned char, 3>& colour) const {
    long pen = static_cast<long>(x) << 6;
    int prev = -1;
    for (char c : text) {
        const int i = slot(c);
        if (prev >= 0) pen += impl_->kern(prev, i);
        prev = i;
        const impl::glyph& g = impl_->glyphs[i];
        if (!g.drawn) continue;
        const int gx = static_cast<int>(pen >> 6) + g.left, gy = baseline - g.top;
        for (unsigned row = 0; row < g.rows; ++row)
            for (unsigned col = 0; col < g.width; ++col) {
                const unsigned char cov = g.coverage[static_cast<std::size_t>(row) * g.width + col];
                if (cov) img.blend(gx + static_cast<int>(col), gy + static_cast<int>(row), colour, cov / 255.0f);
            }
        pen += g.draw_advance;
    }
    return static_cast<int>(pen >> 6);
}

}  // namespace tvvr::output
