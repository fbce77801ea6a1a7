// Frame files: names, attributes, and the writers and readers of EXR and PNG frames.
#pragma once

#include <array>
#include <cstddef>
#include <filesystem>
#include <string>
#include <vector>

#include <optional>

#include "common/camera_params.hpp"
#include "common/image.hpp"
#include "output/rgb_image.hpp"

namespace tvvr::output {

enum class format { exr, png };

// What a frame's EXR header records besides its pixels.
struct frame_attributes {
    int time_step = 0;        // index of the volume in the series
    std::string source_file;  // the volume it was rendered from
    tvvr::camera_params camera{};
    int frame_index = 0;      // the orbit's frame (usually time_step)
    // What PNG and movie frames draw as annotations, recorded instead of drawn (EXR pixels stay data).
    std::optional<double> time;    // tvvr.time: the step's physical time, when the series has one
    std::string time_label;        // tvvr.timeLabel: "t = 12.50" or "step 13 / 32"
    std::string transfer_function; // tvvr.transferFunction: the colour map's name
    double range_lo = 0, range_hi = 1;  // tvvr.rangeMin / tvvr.rangeMax: the data values it spans
    bool range_per_step = false;        // tvvr.range: "per-step" (its own step's min/max) or "series"
    std::string title;             // tvvr.title, when --title gave one
};

// "frame_0000.exr", "frame_0001.png": zero-padded to 4 digits (more when the index needs them),
// ready for ffmpeg -i frame_%04d.png.
std::string frame_name(int index, format f);

// OpenEXR, half RGBA, premultiplied (the EXR convention), zip compression, with the attributes
// tvvr.timeStep, tvvr.frameIndex, tvvr.sourceFile and tvvr.camera (a "key=value ..." string),
// plus tvvr.azimuth / elevation / distance / fov (floats). Written to ".NAME.tmp" in the same
// directory, then renamed: the file appears only complete. Throws tvvr::error naming the path.
void write_exr(const std::filesystem::path& path, const tvvr::image& frame, const frame_attributes& attrs);

// PNG, 8-bit RGB: the frame composited over `background` (linear values, no gamma curve, as the
// transfer function's colours are meant to be seen). Same temporary-then-rename rule.
void write_png(const std::filesystem::path& path, const tvvr::image& frame, std::array<float, 3> background);
// PNG of a picture already over its background (and annotated).
void write_png(const std::filesystem::path& path, const rgb_image& picture);

// The bytes of that PNG file, encoded in memory (the live view serves them). Throws tvvr::error.
std::vector<std::byte> encode_png(const tvvr::image& frame, std::array<float, 3> background);
std::vector<std::byte> encode_png(const rgb_image& picture);

struct exr_frame {
    tvvr::image image;  // premultiplied RGBA floats from the halves
    frame_attributes attributes;
};
// Reads a frame written by write_exr. Throws tvvr::error naming the path for an unreadable file.
exr_frame read_exr(const std::filesystem::path& path);

// Reads a PNG as 8-bit RGB (3 bytes a pixel, row-major) with its size; throws tvvr::error.
using png_pixels = rgb_image;
png_pixels read_png(const std::filesystem::path& path);

// Whether `path` is a complete, readable frame (by its extension, .exr or .png): --resume keeps
// such frames and re-renders the rest. Never throws for a bad file.
bool is_valid_frame(const std::filesystem::path& path);

}  // namespace tvvr::output
