// What the live view knows of its run, on the server's thread: the metrics rows of the frames
// done, in the order they appeared, and their PNGs (a bounded cache, then the run's files).
#pragma once

#include <cstddef>
#include <deque>
#include <map>
#include <memory>
#include <string>
#include <vector>

#include "metrics/metrics.hpp"
#include "serve/frame_dir.hpp"
#include "serve/settings.hpp"

namespace tvvr::serve {

using png_bytes = std::shared_ptr<const std::string>;

// Used only by the server's thread (no locking): the host's updates reach it through the
// hand-off, and every request reads it there.
class frame_store {
public:
    // Frame files larger than `frame_file_limit` are not read (their requests fail, see png()).
    frame_store(run_info info, std::size_t cache_bytes, std::size_t frame_file_limit = default_frame_file_limit);

    const run_info& info() const { return info_; }
    // Frames that appeared, in order (one row each); a step seen again replaces its row.
    void add_rows(const std::vector<metrics::frame_record>& rows);
    // A frame that exists as a file but has no row (tvvr view without a metrics CSV).
    void add_step(int step);
    // The encoded PNG of a frame just assembled: kept newest first within the cache's bytes.
    void put_png(int step, png_bytes png);
    // The newest frame is `step`, left in its file (not encoded: nobody was connected).
    void set_latest(int step) { pushed_latest_ = step; }
    // The run ended (or a finished run's directory was read): nothing more will come.
    void finish() { finished_ = true; }
    bool finished() const { return finished_; }

    bool done(int step) const { return index_.count(step) != 0; }
    int frames_done() const { return static_cast<int>(order_.size()); }
    // The step of the newest frame with a PNG (the last one pushed, else the last that appeared);
    // -1 before any.
    int latest_step() const;
    // The PNG of a frame done: cached, else read back from the run's directory (an EXR is
    // converted and cached). Empty when the frame is not done or was never kept (--no-output).
    // Files are read through frame_dir: only regular files of the directory, no link followed,
    // at most the limit. Throws tvvr::error naming the file when that file cannot be read, is a
    // link or not a regular file, is larger than the limit, or (an EXR) cannot be converted,
    // also for lack of memory.
    png_bytes png(int step);

    // GET /api/run and /api/frames (rows from position `from` of the appearance order on).
    std::string run_json() const;
    std::string frames_json(std::size_t from) const;
    // The rows at positions [from, end) of the appearance order as a JSON array of arrays.
    std::string rows_json(std::size_t from) const;

private:
    run_info info_;
    frame_dir dir_;  // info_.frames_dir
    std::size_t cache_limit_;
    std::size_t cache_used_ = 0;
    std::deque<std::pair<int, png_bytes>> cache_;  // newest at the front
    std::vector<int> order_;                       // steps, in the order they appeared
    std::vector<metrics::frame_record> rows_;      // parallel to order_; has_row_ says which are real
    std::vector<bool> has_row_;
    std::map<int, std::size_t> index_;             // step -> position in order_
    int pushed_latest_ = -1;
    bool finished_ = false;
};

}  // namespace tvvr::serve
