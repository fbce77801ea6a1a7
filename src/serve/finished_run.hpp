// What tvvr view serves: a finished run's directory read once into the live view's store.
#pragma once

#include <filesystem>

#include "serve/frame_store.hpp"

namespace tvvr::serve {

// The frames in `dir` (frame_NNNN.png / .exr, found by listing the directory) and the rows of
// `metrics_csv` (a --metrics file; empty: dir/metrics.csv when there is one), in the order the
// frames appeared; frames without a row follow in step order. Throws tvvr::error naming the
// directory or the file when there is nothing to show, or the CSV is not a regular file of at
// most csv_limit_bytes (common/read_file.hpp: 256 MiB, checked before it is read) or not a frames CSV. Frame files are
// listed only when they are regular files (lstat), and read through frame_dir with
// `frame_file_limit`.
frame_store load_finished_run(const std::filesystem::path& dir, std::filesystem::path metrics_csv,
                              std::size_t cache_bytes, std::size_t frame_file_limit = default_frame_file_limit);

}  // namespace tvvr::serve
