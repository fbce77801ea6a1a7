// A contact sheet: the PNG frames of a run side by side in one picture, to see a run at a glance.
#pragma once

#include <filesystem>
#include <vector>

namespace tvvr::app {

// Tiles `frames` (PNG files of one size) into a grid of `columns`, halving each frame's size
// when `half` is set, and writes the grid to `out` as PNG. Throws tvvr::error naming the file.
void write_contact_sheet(const std::vector<std::filesystem::path>& frames, const std::filesystem::path& out, int columns,
                         bool half);

}  // namespace tvvr::app
