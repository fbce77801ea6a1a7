// The output part of a run: which frame files go where, what is drawn on them, the movie, the
// contact sheet and the CSV files, as asked.
#pragma once

#include <array>
#include <filesystem>
#include <string>

#include "common/names.hpp"
#include "output/annotate.hpp"
#include "output/movie.hpp"

namespace tvvr::output {

enum class frame_format { exr, png, both, none };  // none: only the movie
inline constexpr enum_name<frame_format> frame_format_names[] = {
    {frame_format::exr, "exr"}, {frame_format::png, "png"}, {frame_format::both, "both"}, {frame_format::none, "none"}};

// What a caller asks of the run's outputs (pipeline::options::output); the run plan holds it
// checked (pipeline::run_plan::output), `variable` filled in.
struct settings {
    bool write_frames = true;  // false: --no-output (frames appear when assembled)
    std::filesystem::path out_dir;
    frame_format format = frame_format::exr;
    std::array<float, 3> background{0.0f, 0.0f, 0.0f};
    annotation_set annotations;  // drawn on PNG and movie frames, recorded in EXR headers
    std::string variable;        // the legend's caption; empty: the series' array's, as ParaView titles it (output::legend_caption)
    // How the time label prints a physical time: filled in by the plan from annotations'
    // time_format and time_units and the series' times (output::make_time_axis).
    output::time_axis time_axis;
    std::filesystem::path movie;  // --movie: .mp4 or .webm, empty for none
    output::movie_settings movie_settings;  // --fps, --crf
    // --resume: the frames of the same run that are there are kept (pipeline::decide_output). With
    // --movie, the movie is made from the PNG frame files of the whole timeline once the run has
    // rendered the missing ones (it needs PNG frames), not fed frame by frame.
    bool resume = false;
    bool overwrite = false;                // --overwrite: another run's frames there are replaced
    std::filesystem::path contact_sheet;   // --contact-sheet FILE.png after the run; empty: none
    int sheet_tiles = 16;                  // --contact-sheet-frames
    std::filesystem::path metrics_csv;     // --metrics: one row per frame; empty: none
    std::filesystem::path summary_csv;     // --summary: one row appended for the run; empty: none

    bool movie_from_files() const { return resume && !movie.empty(); }
};

// The checks that need no file system, each throwing tvvr::error (tvvr::usage_error for
// options that cannot go together) that names the option: --movie's extension, with
// --no-output, or with --resume but without PNG frames; --fps in 1..240; --crf without --movie
// or beyond its codec's bounds; --format none without --movie; --resume with --no-output; a
// --contact-sheet that is not .png or has no frame files to sample; --contact-sheet-frames in
// 1..1024. Whether the files can be written is the plan's check (pipeline::make_plan).
void check(const settings& s);

}  // namespace tvvr::output
