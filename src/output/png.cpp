// PNG frames for quick looks (written with libpng's full API, read with its simplified one), names,
// and the validity check.
#include <png.h>
#include <zlib.h>

#include <csetjmp>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <string>
#include <utility>

#include "common/error.hpp"
#include "common/memory.hpp"
#include "output/frame.hpp"
#include "output/write_file.hpp"

namespace tvvr::output {

std::string frame_name(int index, format f) {
    char buf[32];
    std::snprintf(buf, sizeof buf, "frame_%04d.%s", index, f == format::exr ? "exr" : "png");
    return buf;
}

rgb_image over_background(const tvvr::image& frame, std::array<float, 3> background) {
    rgb_image out(frame.width, frame.height);
    for (std::size_t i = 0; i < frame.pixels(); ++i) {
        const float* p = &frame.rgba[4 * i];
        for (int c = 0; c < 3; ++c) {
            const float v = p[c] + (1.0f - p[3]) * background[static_cast<std::size_t>(c)];
            out.rgb[3 * i + static_cast<std::size_t>(c)] = static_cast<unsigned char>(std::lround(std::clamp(v, 0.0f, 1.0f) * 255.0f));
        }
    }
    return out;
}

void write_png(const std::filesystem::path& path, const tvvr::image& frame, std::array<float, 3> background) {
    if (frame.width < 1 || frame.height < 1 || frame.rgba.size() != frame.pixels() * 4)
        throw error(path.string() + ": cannot write an empty or malformed frame");
    write_png(path, over_background(frame, background));
}

namespace {

// What encode_png's libpng callbacks share: the output and the first error's text.
struct png_sink {
    std::vector<std::byte> bytes;
    char message[160] = "";
};

extern "C" void png_sink_write(png_structp p, png_bytep data, png_size_t n) {
    auto* sink = static_cast<png_sink*>(png_get_io_ptr(p));
    bool ok = true;
    try {
        const auto* b = reinterpret_cast<const std::byte*>(data);
        sink->bytes.insert(sink->bytes.end(), b, b + n);
    } catch (...) {  // no exception may cross libpng's C frames
        ok = false;
    }
    if (!ok) png_error(p, "out of memory");
}
extern "C" void png_sink_flush(png_structp) {}
extern "C" [[noreturn]] void png_sink_error(png_structp p, png_const_charp msg) {
    auto* sink = static_cast<png_sink*>(png_get_error_ptr(p));
    std::snprintf(sink->message, sizeof sink->message, "%s", msg);
    png_longjmp(p, 1);
}
extern "C" void png_sink_warning(png_structp, png_const_charp) {}

}  // namespace

// libpng's full API, for the compression settings the simplified one does not offer: the Paeth
// filter on every row and zlib's run-length strategy encode a 256^2 frame 3-4 times faster than
// the simplified API's adaptive filters at zlib level 6, for files 9-15 % larger (lossless
// either way; docs/benchmarks.md, "PNG encoding").
std::vector<std::byte> encode_png(const rgb_image& picture) {
    if (picture.width < 1 || picture.height < 1 || picture.rgb.size() != static_cast<std::size_t>(picture.width) * static_cast<std::size_t>(picture.height) * 3)
        throw error("cannot encode an empty or malformed frame as PNG");
    png_sink sink;
    const std::size_t reserve = picture.rgb.size() / 4 + 1024;
    allocating("encoding a PNG frame", reserve, [&] { sink.bytes.reserve(reserve); });
    png_structp p = png_create_write_struct(PNG_LIBPNG_VER_STRING, &sink, png_sink_error, png_sink_warning);
    if (p == nullptr) throw error("not enough memory for encoding a PNG frame (libpng: cannot create its state)");
    png_infop info = png_create_info_struct(p);
    const auto* rows = reinterpret_cast<png_const_bytep>(picture.rgb.data());
    const std::size_t stride = static_cast<std::size_t>(picture.width) * 3;
    // Only trivially destructible locals live between setjmp and a longjmp to it.
    if (info == nullptr || setjmp(png_jmpbuf(p))) {
        png_destroy_write_struct(&p, &info);
        const std::string msg = sink.message[0] ? sink.message : "out of memory";
        // libpng's own allocations (zlib's state) and the output's say "out of memory" or
        // "insufficient memory".
        if (msg.find("memory") != std::string::npos) throw error("not enough memory for encoding a PNG frame (libpng: " + msg + ")");
        throw error("cannot encode PNG: " + msg);
    }
    png_set_write_fn(p, &sink, png_sink_write, png_sink_flush);
    png_set_IHDR(p, info, static_cast<png_uint_32>(picture.width), static_cast<png_uint_32>(picture.height), 8, PNG_COLOR_TYPE_RGB,
                 PNG_INTERLACE_NONE, PNG_COMPRESSION_TYPE_BASE, PNG_FILTER_TYPE_BASE);
    png_set_filter(p, PNG_FILTER_TYPE_BASE, PNG_FILTER_PAETH);
    png_set_compression_strategy(p, Z_RLE);
    png_set_compression_level(p, 1);
    png_write_info(p, info);
    for (int y = 0; y < picture.height; ++y) png_write_row(p, rows + static_cast<std::size_t>(y) * stride);
    png_write_end(p, info);
    png_destroy_write_struct(&p, &info);
    return std::move(sink.bytes);
}

std::vector<std::byte> encode_png(const tvvr::image& frame, std::array<float, 3> background) {
    if (frame.width < 1 || frame.height < 1 || frame.rgba.size() != frame.pixels() * 4)
        throw error("cannot encode an empty or malformed frame as PNG");
    return encode_png(over_background(frame, background));
}

void write_png(const std::filesystem::path& path, const rgb_image& picture) {
    std::vector<std::byte> bytes;
    try {
        bytes = encode_png(picture);
    } catch (const error& e) {
        throw error(path.string() + ": " + e.what());
    }
    // Encoded in memory, then written with checked writes (see write_parts_to).
    write_whole_file(path, {std::span<const std::byte>(bytes)});
}

png_pixels read_png(const std::filesystem::path& path) {
    png_image img;
    std::memset(&img, 0, sizeof img);
    img.version = PNG_IMAGE_VERSION;
    if (!png_image_begin_read_from_file(&img, path.c_str())) throw error(path.string() + ": cannot read PNG: " + img.message);
    img.format = PNG_FORMAT_RGB;
    png_pixels out;
    out.width = static_cast<int>(img.width);
    out.height = static_cast<int>(img.height);
    out.rgb.resize(PNG_IMAGE_SIZE(img));
    if (!png_image_finish_read(&img, nullptr, out.rgb.data(), 0, nullptr)) {
        const std::string msg = img.message;
        png_image_free(&img);
        throw error(path.string() + ": cannot read PNG: " + msg);
    }
    return out;
}

bool is_valid_frame(const std::filesystem::path& path) {
    std::error_code ec;
    if (!std::filesystem::is_regular_file(path, ec)) return false;
    try {
        if (path.extension() == ".exr") {
            (void)read_exr(path);  // reads every pixel: a truncated file fails here
            return true;
        }
        if (path.extension() == ".png") {
            (void)read_png(path);
            return true;
        }
    } catch (const std::bad_alloc&) {
        throw;  // not a bad frame: a frame that reads back must not be rendered again for it
    } catch (const std::exception&) {
        return false;
    }
    return false;
}

}  // namespace tvvr::output
