// Refusing paths that are not regular files before opening them: a FIFO would block the open
// forever, a directory opens but reads nothing, and either would be reported as something else.
#pragma once

#include <filesystem>
#include <string>
#include <system_error>

#include "common/error.hpp"

namespace tvvr {

// Throws tvvr::error naming `path` when it exists and is a directory or not a regular file
// (FIFO, socket, device). A path that does not exist is left to the caller's open to report.
// `expected` says what the file should have been ("a NRRD file").
inline void require_regular_file(const std::filesystem::path& path, const std::string& expected) {
    std::error_code ec;
    const auto st = std::filesystem::status(path, ec);
    if (ec || !std::filesystem::exists(st) || std::filesystem::is_regular_file(st)) return;
    if (std::filesystem::is_directory(st)) throw error(path.string() + ": is a directory, expected " + expected);
    throw error(path.string() + ": is not a regular file (a FIFO, socket or device), expected " + expected);
}

}  // namespace tvvr
