// A contact sheet: the frames of a run side by side in one picture, each tile labelled with its
// step or time, to see a run at a glance.
#pragma once

#include <array>
#include <filesystem>
#include <string>
#include <vector>

namespace tvvr::app {

// Tiles `frames` (PNG files, or EXR files composited over `background`, all of one size) into a
// grid of `columns`, halving each frame's size when `half` is set, draws labels[i] (when given)
// in the corner of tile i, and writes the grid to `out` as PNG. Throws tvvr::error naming the file.
void write_contact_sheet(const std::vector<std::filesystem::path>& frames, const std::vector<std::string>& labels,
                         const std::filesystem::path& out, int columns, bool half, std::array<float, 3> background);

}  // namespace tvvr::app
