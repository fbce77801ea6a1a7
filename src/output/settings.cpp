// The checks of a run's output settings that need no file system.
#include "output/settings.hpp"

#include <string>

#include "common/error.hpp"

namespace tvvr::output {

void check(const settings& s) {
    if (s.resume && !s.write_frames) throw tvvr::usage_error("--resume needs frames: it cannot go with --no-output");
    if (s.movie_settings.crf) {
        const std::string text = std::to_string(*s.movie_settings.crf);
        if (s.movie.empty()) throw tvvr::usage_error("--crf " + text + ": sets the quality of a --movie; give --movie FILE too");
    }
    if (!s.movie.empty()) {
        if (!s.write_frames) throw tvvr::error("--movie " + s.movie.string() + ": cannot go with --no-output");
        check_movie_path(s.movie);
        if (s.movie_settings.crf) {
            const crf_bound limit = crf_limit(s.movie);
            if (*s.movie_settings.crf < 0 || *s.movie_settings.crf > limit.max)
                throw tvvr::usage_error("--crf " + std::to_string(*s.movie_settings.crf) + ": expected 0 to " + std::to_string(limit.max) +
                                        " for " + limit.codec + " (" + s.movie.string() + ")");
        }
        if (s.movie_from_files() && s.format != frame_format::png && s.format != frame_format::both)
            throw tvvr::error("--movie " + s.movie.string() + " with --resume: the movie is made from the PNG frame files, so it "
                              "needs --format png or both, not " + std::string(name_in(frame_format_names, s.format)));
    }
    if (s.movie_settings.fps < 1 || s.movie_settings.fps > 240) throw tvvr::error("--fps " + std::to_string(s.movie_settings.fps) + ": expected 1 to 240");
    if (s.format == frame_format::none && s.movie.empty() && s.write_frames)
        throw tvvr::error("--format none writes no frames: give --movie FILE, or --no-output to render without writing");
    if (!s.contact_sheet.empty()) {
        const std::string sheet = s.contact_sheet.string();
        if (!s.write_frames || s.format == frame_format::none)
            throw tvvr::usage_error("--contact-sheet " + sheet + ": needs frame files (not --no-output or --format none)");
        if (s.contact_sheet.extension() != ".png") throw tvvr::usage_error("--contact-sheet " + sheet + ": expected a .png file");
    }
    if (s.sheet_tiles < 1 || s.sheet_tiles > 1024)
        throw tvvr::usage_error("--contact-sheet-frames " + std::to_string(s.sheet_tiles) + ": expected 1 to 1024");
}

}  // namespace tvvr::output
