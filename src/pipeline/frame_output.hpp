// What the host does with each assembled frame: the EXR as pure data (annotation values in its
// header), PNG and movie frames over the background with their annotations, and the movie fed
// in frame order whatever group finished first.
#pragma once

#include <map>
#include <memory>
#include <optional>

#include "output/annotate.hpp"
#include "output/frame.hpp"
#include "output/movie.hpp"
#include "pipeline/plan.hpp"

namespace tvvr::pipeline {

// Built by animate() on the calling thread before the run starts, so that a missing font or a
// movie that cannot be created fails before the first read. Afterwards used only on the host's
// frame-writer thread (write, skip), and by animate() once that thread is joined (finish).
class frame_output {
public:
    explicit frame_output(const run_plan& plan);

    // The frame of `view` (its position view.frame, its number on the timeline view.point.number)
    // is assembled: writes its files, named by its number, and, in order, its movie frame. `img`
    // is not changed. Throws tvvr::error naming the file that failed.
    void write(const frame_view& view, const tvvr::image& img);
    // Frame `frame` will never come (--on-error skip): the movie goes on without it.
    void skip(int frame);
    // Finalises the movie with every frame that came in order; frames after a gap that never
    // filled (a stopped run) are left out. Without finish() the movie is finalised all the same
    // when this object goes (a failed run), see output::movie_writer.
    void finish();
    int movie_frames() const { return movie_ ? movie_->frames() : 0; }

private:
    void feed_movie();

    const run_plan& plan_;
    std::unique_ptr<output::annotator> annotator_;
    std::unique_ptr<output::movie_writer> movie_;
    std::map<int, std::optional<output::rgb_image>> pending_;  // frames waiting for an earlier one; nullopt: skipped
    int next_ = 0;  // the frame the movie needs next
};

// --resume with --movie (plan.movie_from_files): writes plan.movie from the PNG frame files of
// every frame of the timeline, in order, once all of them are there. Returns the frames in it.
// Throws tvvr::error naming the first frame file that is missing or unreadable (the movie is then
// not written). Any thread, after the run.
int write_movie_from_frames(const run_plan& plan);

}  // namespace tvvr::pipeline
