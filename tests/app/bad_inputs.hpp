// The bad-input cases' harness, shared by test_bad_readers.cpp, test_bad_options.cpp and
// test_bad_output.cpp: each case runs the real tvvr binary in a fresh copy of tests/data/bad/ and
// must give one line on stderr naming the file or option and the problem, a non-zero exit, no
// signal, no hang, no core dump, and nothing left in the output directory.
#pragma once

#include <boost/test/unit_test.hpp>

#include <fcntl.h>
#include <hdf5.h>
#include <netcdf.h>
#include <signal.h>
#include <spawn.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <functional>
#include <limits>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

extern char** environ;

namespace tvvr::test::bad_inputs {

namespace fs = std::filesystem;

// A fresh copy of tests/data/bad/ per case, so that cases cannot see each other's files.
struct case_dir {
    fs::path path;
    case_dir() {
        const char* src = std::getenv("TVVR_SOURCE_DIR");
        BOOST_TEST_REQUIRE(src != nullptr);
        path = fs::temp_directory_path() / ("tvvr-bad-" + std::to_string(::getpid()) + "-" + std::to_string(counter++));
        fs::remove_all(path);
        fs::copy(fs::path(src) / "tests/data/bad", path, fs::copy_options::recursive);
    }
    ~case_dir() {
        std::error_code ec;
        fs::remove_all(path, ec);
    }
    static inline int counter = 0;
};

struct outcome {
    bool exited = false;     // ended by exit(), not by a signal
    int status = -1;         // exit status, or the signal
    bool core = false;       // the kernel says it dumped core
    bool timed_out = false;  // killed by us after the limit
    std::string err;
};

// Runs build/tvvr with `args` in `cwd`, stdin from /dev/null, stdout and stderr to files; kills it
// after `limit` (a hang fails the case instead of the suite).
inline outcome run_tvvr(const std::vector<std::string>& args, const fs::path& cwd, std::chrono::seconds limit = std::chrono::seconds(60)) {
    const char* build = std::getenv("TVVR_BUILD_DIR");
    BOOST_TEST_REQUIRE(build != nullptr);
    const std::string exe = std::string(build) + "/tvvr";
    const fs::path out_file = cwd / ".stdout", err_file = cwd / ".stderr";
    posix_spawn_file_actions_t fa;
    posix_spawn_file_actions_init(&fa);
    posix_spawn_file_actions_addopen(&fa, 0, "/dev/null", O_RDONLY, 0);
    posix_spawn_file_actions_addopen(&fa, 1, out_file.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    posix_spawn_file_actions_addopen(&fa, 2, err_file.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    // The child runs in the case's folder: file names in messages are then the short names.
    std::vector<std::string> full = {"/bin/sh", "-c", "cd \"$0\" && exec \"$@\"", cwd.string(), exe};
    full.insert(full.end(), args.begin(), args.end());
    std::vector<char*> argv;
    for (auto& a : full) argv.push_back(a.data());
    argv.push_back(nullptr);
    pid_t pid = 0;
    const int rc = posix_spawn(&pid, "/bin/sh", &fa, nullptr, argv.data(), environ);
    posix_spawn_file_actions_destroy(&fa);
    BOOST_TEST_REQUIRE(rc == 0);
    outcome o;
    int st = 0;
    const auto deadline = std::chrono::steady_clock::now() + limit;
    while (true) {
        const pid_t r = waitpid(pid, &st, WNOHANG);
        if (r == pid) break;
        if (std::chrono::steady_clock::now() > deadline) {
            o.timed_out = true;
            kill(pid, SIGKILL);
            waitpid(pid, &st, 0);
            break;
        }
        std::this_thread::sleep_for(std::chrono::milliseconds(5));
    }
    o.exited = WIFEXITED(st);
    o.status = o.exited ? WEXITSTATUS(st) : WTERMSIG(st);
    o.core = !o.exited && WCOREDUMP(st);
    std::ifstream in(err_file);
    std::stringstream ss;
    ss << in.rdbuf();
    o.err = ss.str();
    fs::remove(out_file);
    fs::remove(err_file);
    return o;
}

inline std::size_t count_lines(const std::string& s) {
    std::size_t n = 0;
    for (char c : s) n += c == '\n';
    return n;
}

// Names of files below `dir` (recursively), or nothing when it does not exist.
inline std::vector<std::string> files_under(const fs::path& dir) {
    std::vector<std::string> names;
    std::error_code ec;
    if (!fs::exists(dir, ec)) return names;
    for (const auto& e : fs::recursive_directory_iterator(dir, ec)) names.push_back(e.path().filename().string());
    return names;
}

struct bad_case {
    std::string name;
    std::vector<std::string> args;               // after "tvvr"; "OUT" is replaced by the output folder
    std::vector<std::string> expect;             // each must appear in the one line
    std::function<void(const fs::path&)> setup;  // makes what the case needs in its folder
};

inline void write_bytes(const fs::path& p, const std::string& bytes) { std::ofstream(p, std::ios::binary) << bytes; }

inline std::string header(const std::string& type, const std::string& sizes, const std::string& extra = "") {
    return "NRRD0004\ntype: " + type + "\ndimension: 3\nsizes: " + sizes + "\nencoding: raw\nendian: little\n" + extra;
}

template <class T>
std::string voxels_of(const std::vector<T>& v) {
    return std::string(reinterpret_cast<const char*>(v.data()), v.size() * sizeof(T));
}

// A step of a series: attached NRRD, `n`^3 voxels of `type`.
inline void write_step(const fs::path& p, const std::string& type, int n, std::size_t voxel_size) {
    const std::string sizes = std::to_string(n) + " " + std::to_string(n) + " " + std::to_string(n);
    write_bytes(p, header(type, sizes) + "\n" + std::string(static_cast<std::size_t>(n * n * n) * voxel_size, '\1'));
}

// Checks everything the issue asks of one bad input.
inline void check_case(const bad_case& c) {
    BOOST_TEST_CONTEXT("case " << c.name) {
        case_dir dir;
        if (c.setup) c.setup(dir.path);
        const fs::path out = dir.path / "out";
        std::vector<std::string> args;
        for (const auto& a : c.args) args.push_back(a == "OUT" ? out.string() : a);
        const outcome o = run_tvvr(args, dir.path);
        BOOST_TEST(!o.timed_out, "it hung");
        BOOST_TEST(o.exited, "it died of signal " << o.status);
        BOOST_TEST(!o.core);
        BOOST_TEST(o.status != 0);
        BOOST_TEST(count_lines(o.err) == 1u, "stderr has " << count_lines(o.err) << " lines: " << o.err);
        BOOST_TEST(o.err.rfind("tvvr: ", 0) == 0, o.err);
        for (const auto& e : c.expect) BOOST_TEST(o.err.find(e) != std::string::npos, "'" << e << "' not in: " << o.err);
        BOOST_TEST(o.err.find("internal error") == std::string::npos, o.err);
        // Nothing half-made: no frame, no temporary, no core file.
        const auto left = files_under(out);
        BOOST_TEST(left.empty(), left.size() << " files left in the output folder, the first " << (left.empty() ? "" : left[0]));
        BOOST_TEST(!fs::exists(dir.path / "core"));
    }
}

}  // namespace tvvr::test::bad_inputs
