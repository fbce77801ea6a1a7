// The libraries tvvr loads with dlopen on first use instead of linking (common/shared_library.hpp):
// NetCDF's and HDF5's for a file of theirs, FFmpeg's for a movie. A run that needs none of them
// does not load them, and where one does not load, a run that needs it stops with one line that
// names the file it was for and the library. Files of their sonames that are not libraries,
// first on LD_LIBRARY_PATH, stand for a broken install (were tvvr linked with them, every run
// would fail at start-up).
#include <boost/test/unit_test.hpp>

extern "C" {
#include <libavutil/macros.h>
#include <libavutil/version.h>
}

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include "support/spawn.hpp"
#include "support/temp_dir.hpp"
#include "app_helpers.hpp"

namespace fs = std::filesystem;
using tvvr::test::temp_dir;
using tvvr::testing::child_result;
using tvvr::testing::run_tvvr;
using namespace tvvr::test::app;

namespace {

// While it lives, LD_LIBRARY_PATH (which the children inherit) starts with a folder of files
// named `sonames` that are not libraries.
struct broken_libraries {
    std::string saved;
    bool had = false;
    broken_libraries(const fs::path& dir, const std::vector<std::string>& sonames) {
        fs::create_directories(dir);
        for (const auto& so : sonames) std::ofstream(dir / so) << "not a library\n";
        if (const char* before = std::getenv("LD_LIBRARY_PATH")) {
            had = true;
            saved = before;
        }
        ::setenv("LD_LIBRARY_PATH", dir.c_str(), 1);
    }
    ~broken_libraries() {
        if (had)
            ::setenv("LD_LIBRARY_PATH", saved.c_str(), 1);
        else
            ::unsetenv("LD_LIBRARY_PATH");
    }
    broken_libraries(const broken_libraries&) = delete;
    broken_libraries& operator=(const broken_libraries&) = delete;
};

// One line on stderr containing `what`, exit 1, no signal.
void one_line_error(const child_result& r, const std::string& what) {
    BOOST_TEST(r.signal == 0, r.err);
    BOOST_TEST(r.status == 1, r.err);
    BOOST_TEST(lines_of(r.err) == 1u, r.err);
    BOOST_TEST(r.err.find(what) != std::string::npos, r.err);
}

}  // namespace

BOOST_AUTO_TEST_SUITE(libraries_on_first_use)

BOOST_AUTO_TEST_CASE(netcdf_and_hdf5_load_on_first_use_and_a_library_that_does_not_load_is_named) {
    temp_dir d;
    const fs::path formats = fs::path(std::getenv("TVVR_SOURCE_DIR")) / "tests/data/formats";
    fs::copy_file(formats / "netcdf/nc4_4d.nc", d / "t.nc");
    fs::copy_file(formats / "hdf5/chunked_4d.h5", d / "t.h5");
    child_result synth, nrrd, nc, h5;
    {
        const broken_libraries broken(d / "libs", {TVVR_NETCDF_SONAME, TVVR_HDF5_SONAME, TVVR_HDF5_HL_SONAME});
        synth = run_tvvr({"synth", "-o", (d / "s").string(), "--steps", "2", "--size", "16"}, d / "err");
        nrrd = run_tvvr({"render", (d / "s").string(), "-o", (d / "out_nrrd").string(), "-q"}, d / "err");
        nc = run_tvvr({"render", (d / "t.nc").string(), "--var", "temp", "-o", (d / "out_nc").string()}, d / "err");
        h5 = run_tvvr({"render", (d / "t.h5").string(), "-o", (d / "out_h5").string()}, d / "err");
    }
    BOOST_TEST(synth.status == 0, synth.err);
    BOOST_TEST(nrrd.status == 0, nrrd.err);
    BOOST_TEST(fs::exists(d / "out_nrrd" / "frame_0001.png"));
    one_line_error(nc, "t.nc: cannot read NetCDF files: " TVVR_NETCDF_SONAME " did not load");
    one_line_error(h5, "t.h5: cannot read HDF5 files: " TVVR_HDF5_SONAME " did not load");
    BOOST_TEST(!fs::exists(d / "out_nc" / "frame_0000.png"));
}

// FFmpeg's libraries, for --movie: the error was std::terminate (SIGABRT), the movie's
// destructor calling into the libraries that had not loaded.
BOOST_AUTO_TEST_CASE(a_movie_whose_ffmpeg_does_not_load_is_one_line_naming_the_movie_and_the_library) {
    temp_dir d;
    synth(d, "s", "16", "f32", 2);
    const std::string avutil = "libavutil.so." AV_STRINGIFY(LIBAVUTIL_VERSION_MAJOR);
    child_result r;
    {
        const broken_libraries broken(d / "libs", {avutil});
        r = run_tvvr({"render", (d / "s").string(), "-o", (d / "out").string(), "--movie", (d / "m.mp4").string(), "-q"}, d / "err");
    }
    one_line_error(r, "m.mp4: cannot write a movie: " + avutil + " did not load");
    BOOST_TEST(!fs::exists(d / "m.mp4"));
    BOOST_TEST(names_with(d.path(), ".m.mp4").empty());  // no temporary left
    BOOST_TEST(!fs::exists(d / "out" / "frame_0000.png"));
}

BOOST_AUTO_TEST_SUITE_END()
