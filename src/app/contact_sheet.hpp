// A contact sheet: the frames of a run side by side in one picture, each tile labelled with its
// step or time, to see a run at a glance.
#pragma once

#include <array>
#include <filesystem>
#include <string>
#include <vector>

#include "pipeline/plan.hpp"

namespace tvvr::app {

// Tiles `frames` (PNG files, or EXR files composited over `background`, all of one size) into a
// grid of `columns`, halving each frame's size when `half` is set, draws labels[i] (when given)
// in the corner of tile i, and writes the grid to `out` as PNG. Throws tvvr::error naming the file.
void write_contact_sheet(const std::vector<std::filesystem::path>& frames, const std::vector<std::string>& labels,
                         const std::filesystem::path& out, int columns, bool half, std::array<float, 3> background);

// The frames a sheet of `n` tiles shows of a timeline of `frames`: n frame numbers spread evenly
// from the first to the last (all of them when n >= frames), increasing.
std::vector<int> sheet_frames(int frames, int n);

// render --contact-sheet FILE (and tvvr demo's sheet): `n` frames of plan's timeline sampled
// evenly, read back from plan.out_dir (the EXR frames over the background where the run wrote
// them, else the PNG ones), each labelled with its time ("t = 1.25" where the files give times,
// "step 3 / 16" when frames are steps, "frame 7 / 64" otherwise), in ceil(sqrt(n)) columns at
// half size beyond 8 tiles. Throws tvvr::error naming a frame file that is missing.
void write_run_contact_sheet(const pipeline::run_plan& plan, const std::filesystem::path& out, int n);

}  // namespace tvvr::app
