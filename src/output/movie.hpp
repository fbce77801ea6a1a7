// The movie of a run, encoded as its frames arrive through FFmpeg's libraries (libavformat,
// libavcodec, libswscale), not by spawning a program: .mp4 as H.264 and .webm as VP9, both yuv420p.
#pragma once

#include <filesystem>
#include <optional>
#include <memory>

#include "output/rgb_image.hpp"

namespace tvvr::output {

struct movie_settings {
    int fps = 24;
    // FFmpeg's constant rate factor, within the codec's bounds (crf_limit): lower is better and
    // larger. None: the codec's usual default (23 for H.264, 31 for VP9).
    std::optional<int> crf;
};

// Whether `path` names a movie tvvr can write (.mp4 or .webm); the message says why not.
// Throws tvvr::error naming the path.
void check_movie_path(const std::filesystem::path& path);

// The largest --crf the movie's codec takes, as FFmpeg's encoders do: 51 for H.264 (.mp4), 63 for
// VP9 (.webm); the smallest is 0. Throws tvvr::error as check_movie_path does.
struct crf_bound {
    int max;
    const char* codec;  // "H.264", "VP9"
};
crf_bound crf_limit(const std::filesystem::path& path);

// Encodes frames of one size into `path`, written to a temporary beside it (a unique
// ".NAME.XXXXXX.tmp", created exclusively: common/write_file.hpp) and renamed into place by
// finish(). Odd sizes are padded by one column or row (the edge repeated): yuv420p needs
// even ones. The encoder runs on the calling thread (one encoder thread, off the nodes). Owned by
// one thread.
class movie_writer {
public:
    // `settings` are valid (output::check: --fps in 1..240, --crf within the codec's bounds).
    // Throws tvvr::error naming the path when the container or encoder cannot be set up.
    movie_writer(const std::filesystem::path& path, int width, int height, const movie_settings& settings);
    // A writer dropped without finish() (a failed or interrupted run) still finalises the frames
    // it has into a playable movie under the final name; with none, it leaves no file.
    ~movie_writer();
    movie_writer(const movie_writer&) = delete;
    movie_writer& operator=(const movie_writer&) = delete;

    // Appends one frame (the size given at construction). Throws tvvr::error naming the path.
    void add(const rgb_image& frame);
    // Flushes the encoder, writes the container's index, renames the file into place.
    void finish();
    int frames() const;

private:
    struct impl;
    std::unique_ptr<impl> impl_;
};

}  // namespace tvvr::output
