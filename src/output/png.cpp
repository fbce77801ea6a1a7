// PNG frames for quick looks (libpng's simplified API: no setjmp), names, and the validity check.
#include <png.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstring>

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

std::vector<std::byte> encode_png(const rgb_image& picture) {
    if (picture.width < 1 || picture.height < 1 || picture.rgb.size() != static_cast<std::size_t>(picture.width) * static_cast<std::size_t>(picture.height) * 3)
        throw error("cannot encode an empty or malformed frame as PNG");
    png_image img;
    std::memset(&img, 0, sizeof img);
    img.version = PNG_IMAGE_VERSION;
    img.width = static_cast<png_uint_32>(picture.width);
    img.height = static_cast<png_uint_32>(picture.height);
    img.format = PNG_FORMAT_RGB;
    // One pass into a buffer of libpng's bound for this image (a first call with no buffer to
    // learn the size would compress the whole image twice).
    png_alloc_size_t size = PNG_IMAGE_PNG_SIZE_MAX(img);
    std::vector<std::byte> bytes =
        allocating("encoding a PNG frame", size, [&] { return std::vector<std::byte>(size); });
    if (!png_image_write_to_memory(&img, bytes.data(), &size, 0, picture.rgb.data(), 0, nullptr)) {
        const std::string msg = img.message;
        png_image_free(&img);
        // libpng's own allocations (zlib's state) say "out of memory" or "insufficient memory".
        if (msg.find("memory") != std::string::npos) throw error("not enough memory for encoding a PNG frame (libpng: " + msg + ")");
        throw error("cannot encode PNG: " + msg);
    }
    bytes.resize(size);
    return bytes;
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
    // Encoded in memory, then written with checked writes (see write_bytes_checked).
    write_via_temporary(path, [&](const std::filesystem::path& tmp) { write_bytes_checked(tmp, bytes, path); });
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
