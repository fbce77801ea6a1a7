// The output directory's manifest: what made the frames beside it (the settings that change
// pixels, the timeline, the series' identity, tvvr's version; P and L recorded, not compared by
// --resume), so that --resume keeps only frames of
// the same run and a run never mixes its frames with another's.
#pragma once

#include <filesystem>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "pipeline/options.hpp"
#include "volume/series.hpp"

namespace tvvr::pipeline {

// The file beside the frames, written whole (temporary, rename) before the first frame.
inline constexpr const char* manifest_file_name = "tvvr_run.json";

// Ordered fields, each a name and its text (numbers in their shortest exact form, so equal
// text is equal value).
struct run_manifest {
    std::vector<std::pair<std::string, std::string>> fields;
    const std::string* get(const std::string& name) const;
    void set(const std::string& name, std::string value);
};

// The manifest of a run of `o` on `s`. o.flow.partitions is the L; 0 records L as not yet chosen
// (-L auto before its calibration). The series' identity: sizes, type, spacing, origin, the
// variable, the number of steps, and a digest of each step's file names, offsets, lengths,
// sizes and modification times. A --tf or --camera-path file is recorded with a digest of its
// content. Reads only file metadata and those two small files.
run_manifest manifest_of(const series& s, const options& o);

// The first field in which `there` (the directory's) and `here` (this run's) differ, as
// "NAME X there, Y here"; nullopt when they agree. Fields named in `ignore` are not compared.
std::optional<std::string> manifest_difference(const run_manifest& there, const run_manifest& here,
                                               const std::vector<std::string>& ignore = {});

// What an output directory holds of earlier runs.
struct output_dir_state {
    bool exists = false;
    int frames = 0;  // frame_NNNN.exr / .png files, and temporaries of them
    std::optional<run_manifest> manifest;
    std::string manifest_error;  // the manifest is there but cannot be read: why, one line
};
output_dir_state inspect_output_dir(const std::filesystem::path& dir);

// Writes `m` to dir/tvvr_run.json atomically. Throws tvvr::error naming the file.
void write_manifest(const std::filesystem::path& dir, const run_manifest& m);

// The frame names a set of runs writes: the names listed (this run's steps in its format), and
// every step below `steps_below` in the formats named (the run a manifest describes: its
// series' steps, its format), as output::frame_name spells them ("frame_0002.png"; never
// "frame_00001.png" or "frame_1.exr").
struct frame_names {
    std::vector<std::string> listed;  // sorted
    int steps_below = 0;
    bool exr = false, png = false;
    bool holds(std::string_view name) const;
};

// Removes what earlier runs left in `dir` under the frame names `names` (output_decision::doomed),
// their temporaries (a write that never finished) and the manifest; nothing else: a movie, a CSV,
// names tvvr never writes and the user's own files stay. Returns how many frames and temporaries
// it removed. Throws tvvr::error.
int clear_frames(const std::filesystem::path& dir, const frame_names& names);

// The lock file in the output directory, held (flock) by the run that writes there.
inline constexpr const char* lock_file_name = ".tvvr.lock";

// Holds `dir` for one run while it lives: an exclusive flock on dir/.tvvr.lock, which records
// the holder's pid. A second run into the same directory (--resume and --overwrite too) is
// refused at once: tvvr::error "DIR: in use by another tvvr run (pid N) ...". The lock goes with
// the process however it ends; the file is removed when this object goes (a run killed by
// SIGKILL leaves it, and the next run takes it over).
class output_dir_lock {
public:
    explicit output_dir_lock(const std::filesystem::path& dir);
    ~output_dir_lock();
    output_dir_lock(const output_dir_lock&) = delete;
    output_dir_lock& operator=(const output_dir_lock&) = delete;

private:
    std::filesystem::path file_;
    int fd_ = -1;
};

// After a run: when `dir` holds no frame (the run failed or was stopped before its first), the
// manifest goes too, so a failed run leaves nothing behind.
void drop_manifest_without_frames(const std::filesystem::path& dir);

// What the output directory means for this run, decided before anything is written.
enum class existing_frames {
    refuse,     // frames of another run are an error (the default)
    resume,     // --resume: keep the frames of this same run that read back
    overwrite,  // --overwrite: clear them
    resume_or_overwrite,  // both: keep this run's frames, clear another run's
};
struct output_decision {
    bool clear = false;       // remove the old frames (clear_frames) once the plan is made
    frame_names doomed;       // clear: what clear_frames removes (this run's names, the manifest's)
    bool resuming = false;    // the frames there are this run's
    std::vector<int> frames;  // resuming: the timeline's frames that are missing or do not read back
    int kept = 0;             // resuming: frames kept
};

// Checks o.output.out_dir against this run (o.flow.partitions 0 for -L auto), creating and writing nothing:
//  - no frames there (or no directory): nothing to decide;
//  - frames of the same run (same manifest, P, L and version aside) without --resume: rendered
//    again over themselves;
//  - --resume: the manifest must match in every field but P and L; then the frames that read
//    back are kept;
//  - otherwise (another run, no manifest, a broken one): tvvr::error naming the directory and
//    the first difference, unless --overwrite, which clears them.
output_decision decide_output(const series& s, const options& o, existing_frames mode);

}  // namespace tvvr::pipeline
