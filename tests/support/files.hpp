// Whole files and whole folders as bytes, for tests that compare what a run left on disk.
#pragma once

#include <filesystem>
#include <fstream>
#include <iterator>
#include <map>
#include <string>

namespace tvvr::test {

inline std::string read_all(const std::filesystem::path& p) {
    std::ifstream in(p, std::ios::binary);
    return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

// Every file below `dir` (name relative to it -> bytes): a store or frame folder, to compare whole.
inline std::map<std::string, std::string> snapshot(const std::filesystem::path& dir) {
    std::map<std::string, std::string> m;
    if (!std::filesystem::exists(dir)) return m;
    for (const auto& e : std::filesystem::recursive_directory_iterator(dir))
        if (e.is_regular_file()) m[std::filesystem::relative(e.path(), dir).string()] = read_all(e.path());
    return m;
}

}  // namespace tvvr::test
