// Each reader through the real tvvr binary: `tvvr render` of a series in each format gives the
// same frames, byte for byte, as the NRRD of the same data (tests/data/formats/ref/), and
// `tvvr info` reports the format, variable and times as written.
#include <boost/test/unit_test.hpp>

#include <algorithm>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include <unistd.h>

namespace fs = std::filesystem;

namespace {

std::string source(const std::string& rel) {
    const char* s = std::getenv("TVVR_SOURCE_DIR");
    BOOST_TEST_REQUIRE(s != nullptr);
    return (fs::path(s) / "tests/data/formats" / rel).string();
}

std::string slurp(const fs::path& p) {
    std::ifstream in(p, std::ios::binary);
    std::stringstream ss;
    ss << in.rdbuf();
    return ss.str();
}

// Runs build/tvvr with `args` (each single-quoted), stdout to `out_file`; returns the status.
int tvvr(const std::vector<std::string>& args, const fs::path& out_file) {
    const char* b = std::getenv("TVVR_BUILD_DIR");
    BOOST_TEST_REQUIRE(b != nullptr);
    std::string cmd = std::string("'") + b + "/tvvr'";
    for (const auto& a : args) cmd += " '" + a + "'";
    cmd += " > '" + out_file.string() + "' 2>&1 < /dev/null";
    return std::system(cmd.c_str());
}

struct scratch {
    fs::path path = fs::temp_directory_path() / ("tvvr-formats-" + std::to_string(::getpid()));
    scratch() { fs::create_directories(path); }
    ~scratch() {
        std::error_code ec;
        fs::remove_all(path, ec);
    }
};

std::vector<std::string> frames(const fs::path& dir) {
    std::vector<std::string> v;
    for (const auto& e : fs::directory_iterator(dir))
        if (e.path().extension() == ".png") v.push_back(e.path().filename().string());
    std::sort(v.begin(), v.end());
    return v;
}

// Renders `input` (+ `extra`) and the reference glob, and compares every frame file.
void same_frames(const scratch& s, const std::string& tag, const std::vector<std::string>& input,
                 const std::string& ref_glob, int steps) {
    BOOST_TEST_CONTEXT(tag) {
        // No annotations: the formats' frames carry their own time labels and variable names
        // (the NRRD has neither); the pixels rendered must be the same.
        const std::vector<std::string> common = {"-q", "-P", "2", "--format", "png", "--image", "48x40", "--orbit", "20",
                                                 "--annotate", "none"};
        const fs::path a = s.path / (tag + "_fmt"), r = s.path / (tag + "_ref");
        std::vector<std::string> args = {"render"};
        args.insert(args.end(), input.begin(), input.end());
        args.insert(args.end(), {"-o", a.string()});
        args.insert(args.end(), common.begin(), common.end());
        BOOST_TEST_REQUIRE(tvvr(args, s.path / "log") == 0, slurp(s.path / "log"));
        args = {"render", source(ref_glob), "-o", r.string()};
        args.insert(args.end(), common.begin(), common.end());
        BOOST_TEST_REQUIRE(tvvr(args, s.path / "log") == 0, slurp(s.path / "log"));
        const auto fa = frames(a), fr = frames(r);
        BOOST_TEST(fa.size() == static_cast<std::size_t>(steps));
        BOOST_TEST_REQUIRE((fa == fr));
        for (const auto& f : fa) BOOST_TEST((slurp(a / f) == slurp(r / f)), f << " differs");
    }
}

}  // namespace

BOOST_AUTO_TEST_CASE(every_format_renders_the_frames_of_the_nrrd_of_the_same_data) {
    scratch s;
    same_frames(s, "pvd", {source("pvd/flow.pvd")}, "ref/float_*.nrrd", 3);
    same_frames(s, "series", {source("pvd/flow.vti.series")}, "ref/float_*.nrrd", 3);
    same_frames(s, "legacy", {source("legacy/bin_*.vtk")}, "ref/float_*.nrrd", 3);
    same_frames(s, "netcdf4d", {source("netcdf/classic_4d.nc"), "--var", "temp"}, "ref/float_*.nrrd", 3);
    same_frames(s, "netcdf4", {source("netcdf/nc4_4d.nc"), "--var", "temp"}, "ref/int16_*.nrrd", 3);
    same_frames(s, "hdf5", {source("hdf5/per_file"), "--var", "/fields/density"}, "ref/float_*.nrrd", 3);
    same_frames(s, "hdf5chunked", {source("hdf5/chunked_4d.h5")}, "ref/uint16_*.nrrd", 3);
    same_frames(s, "bov", {source("bov")}, "ref/float_*.nrrd", 3);
    same_frames(s, "nrrd4d", {source("nrrd4d/flow.nrrd")}, "ref/float_*.nrrd", 3);
}

// tests/data/formats/make_quirks.py: each file differs from the plain one only in how it is written.
BOOST_AUTO_TEST_CASE(a_vti_written_with_crlf_two_arrays_of_one_name_or_a_comment_renders_as_the_plain_file) {
    scratch s;
    same_frames(s, "ascii_crlf", {source("vti_quirks/ascii_crlf.vti")}, "vti/ascii.vti", 1);
    same_frames(s, "base64_zlib_crlf", {source("vti_quirks/base64_zlib_crlf.vti")}, "vti/binary_zlib_u32_le.vti", 1);
    same_frames(s, "base64_lines_crlf", {source("vti_quirks/base64_lines_crlf.vti")}, "vti/binary_none_u32_le.vti", 1);
    // The first of two arrays named rho, with --var and without (PointData's Scalars names it).
    same_frames(s, "two_arrays", {source("vti_quirks/two_arrays_one_name.vti")}, "vti/ascii.vti", 1);
    same_frames(s, "two_arrays_var", {source("vti_quirks/two_arrays_one_name.vti"), "--var", "rho"}, "vti/ascii.vti", 1);
    same_frames(s, "comment", {source("vti_quirks/comment_mentions_appended.vti")}, "vti/appended-raw_none_u32_le.vti", 1);
}

// tests/data/formats/make_cf.py: files written by netCDF4 and h5py.
BOOST_AUTO_TEST_CASE(range_attributes_that_are_inverted_or_not_finite_are_not_used_the_values_are_scanned) {
    scratch s;
    // actual_range [5, 1] and valid_range [nan, inf] on classic_4d.nc's data: its frames.
    same_frames(s, "inverted_nc", {source("cf/range_inverted.nc")}, "ref/float_*.nrrd", 3);
    same_frames(s, "not_finite_nc", {source("cf/range_not_finite.nc")}, "ref/float_*.nrrd", 3);
    same_frames(s, "inverted_h5", {source("cf/range_inverted.h5")}, "ref/float_0.nrrd", 1);
    for (const char* f : {"cf/range_inverted.nc", "cf/range_not_finite.nc", "cf/range_inverted.h5"}) {
        BOOST_TEST_REQUIRE(tvvr({"info", source(f)}, s.path / "info") == 0, slurp(s.path / "info"));
        BOOST_TEST(slurp(s.path / "info").find("(from scan of all") != std::string::npos, f << ": " << slurp(s.path / "info"));
    }
}

BOOST_AUTO_TEST_CASE(a_cf_fill_value_renders_as_nan_and_packed_values_as_the_unpacked_ones) {
    scratch s;
    // cf/fill.nc: a wall (x = 11) of _FillValue -9999; cf/fill_nan.nc: the same voxels NaN.
    same_frames(s, "fill", {source("cf/fill.nc")}, "cf/fill_nan.nc", 1);
    // cf/packed.nc: int16 codes, scale_factor 0.125; cf/plain.nc: the float values they code.
    same_frames(s, "packed", {source("cf/packed.nc")}, "cf/plain.nc", 1);
    // The range leaves the fill value out (it was -9999 .. 7.375: an opaque block), and the
    // masked voxels are counted in the run's one line about NaN.
    BOOST_TEST_REQUIRE(tvvr({"info", source("cf/fill.nc")}, s.path / "info") == 0, slurp(s.path / "info"));
    BOOST_TEST(slurp(s.path / "info").find("range:    0 .. 7.375 (from scan") != std::string::npos, slurp(s.path / "info"));
    BOOST_TEST(slurp(s.path / "info").find("type:     float\n") != std::string::npos, slurp(s.path / "info"));
    BOOST_TEST_REQUIRE(tvvr({"render", source("cf/fill.nc"), "-o", (s.path / "fill_run").string(), "--image", "32x32"},
                            s.path / "log") == 0,
                       slurp(s.path / "log"));
    BOOST_TEST(slurp(s.path / "log").find("80 voxels were masked (NaN or infinite; fill values are NaN) over 1 frame") != std::string::npos, slurp(s.path / "log"));
    BOOST_TEST_REQUIRE(tvvr({"info", source("cf/packed.nc")}, s.path / "info") == 0, slurp(s.path / "info"));
    BOOST_TEST(slurp(s.path / "info").find("type:     float\n") != std::string::npos, slurp(s.path / "info"));
}

BOOST_AUTO_TEST_CASE(float32_coordinates_even_within_their_precision_give_the_spacing_and_origin) {
    // cf/coords_float32.nc: x = 1e-3 + i * 0.5e-3, y = -2e-3 + j * 1e-3, z = 3.5e-3 + k * 2e-3, as
    // float32 (their differences vary by float rounding, which the double test took for uneven:
    // the spacing silently became 1).
    scratch s;
    BOOST_TEST_REQUIRE(tvvr({"info", source("cf/coords_float32.nc")}, s.path / "info") == 0, slurp(s.path / "info"));
    const std::string info = slurp(s.path / "info");
    BOOST_TEST(info.find("spacing:  0.0005 0.001 0.002\n") != std::string::npos, info);
    BOOST_TEST(info.find("origin:   0.001 -0.002 0.0035\n") != std::string::npos, info);
}

BOOST_AUTO_TEST_CASE(an_hdf5_virtual_dataset_renders_its_source_found_beside_it) {
    // cf/vds/vds.h5:/rho maps source.h5:/data (step 0 of the float field) by a relative name;
    // read from memory, libhdf5 looked for it in the working directory and drew the fill value.
    scratch s;
    same_frames(s, "vds", {source("cf/vds/vds.h5")}, "ref/float_0.nrrd", 1);
}

BOOST_AUTO_TEST_CASE(netcdf4_and_hdf5_renders_print_no_hdf5_diagnostics) {
    // libnetcdf probes attributes it does not find (_QuantizeBitGroomNumberOfSignificantDigits,
    // ...) through libhdf5, whose automatic error printing is per thread: the steps decoded on
    // the host thread printed HDF5-DIAG stacks, 9 lines each, that -q did not hide.
    scratch s;
    for (const auto& in : std::vector<std::vector<std::string>>{{source("netcdf/nc4_4d.nc"), "--var", "temp"},
                                                               {source("hdf5/chunked_4d.h5")},
                                                               {source("cf/vds/vds.h5")}}) {
        BOOST_TEST_CONTEXT(in[0]) {
            std::vector<std::string> args = {"render"};
            args.insert(args.end(), in.begin(), in.end());
            args.insert(args.end(), {"-o", (s.path / fs::path(in[0]).stem()).string(), "-P", "2", "--image", "32x32"});
            BOOST_TEST_REQUIRE(tvvr(args, s.path / "log") == 0, slurp(s.path / "log"));
            const std::string log = slurp(s.path / "log");
            BOOST_TEST(log.find("HDF5-DIAG") == std::string::npos, log);
            BOOST_TEST(log.find("frames") != std::string::npos, log);  // the summary is there: the log is the run's
        }
    }
}

BOOST_AUTO_TEST_CASE(the_physical_time_of_each_step_is_in_the_metrics_csv) {
    scratch s;
    const fs::path m = s.path / "m.csv";
    BOOST_TEST_REQUIRE(tvvr({"render", source("pvd/flow.pvd"), "-o", (s.path / "f").string(), "-q", "-P", "2",
                             "--image", "16x16", "--no-output", "--metrics", m.string()},
                            s.path / "log") == 0);
    std::istringstream in(slurp(m));
    std::string line;
    std::getline(in, line);
    auto fields = [](const std::string& l) {
        std::vector<std::string> v;
        std::stringstream ss(l);
        for (std::string f; std::getline(ss, f, ',');) v.push_back(f);
        return v;
    };
    const auto header = fields(line);
    const auto at = std::find(header.begin(), header.end(), "time");
    BOOST_TEST_REQUIRE((at != header.end()), line);
    const auto column = static_cast<std::size_t>(at - header.begin());
    std::vector<std::string> times;
    while (std::getline(in, line)) times.push_back(fields(line).at(column));
    BOOST_TEST((times == std::vector<std::string>{"0", "0.25", "0.75"}));
}

BOOST_AUTO_TEST_CASE(the_summary_names_the_range_and_its_source_and_clipping_is_a_warning) {
    scratch s;
    BOOST_TEST_REQUIRE(tvvr({"render", source("pvd/flow.pvd"), "-o", (s.path / "f").string(), "-P", "2", "--image",
                             "16x16", "--no-output"},
                            s.path / "log") == 0);
    const std::string a = slurp(s.path / "log");
    BOOST_TEST(a.find("range 0 .. 8.125 (from headers)") != std::string::npos, a);
    BOOST_TEST(a.find("clipped") == std::string::npos, a);
    BOOST_TEST_REQUIRE(tvvr({"render", source("ref/float_*.nrrd"), "-o", (s.path / "f").string(), "-P", "2", "--image",
                             "16x16", "--no-output", "--range", "0,5"},
                            s.path / "log") == 0);
    const std::string b = slurp(s.path / "log");
    BOOST_TEST(b.find("range 0 .. 5 (from --range)") != std::string::npos, b);
    BOOST_TEST(b.find("lie outside the range 0 .. 5 (from --range) and were clipped to its ends, in steps 0, 1, 2") !=
               std::string::npos, b);
}

BOOST_AUTO_TEST_CASE(info_reports_format_variable_geometry_and_times) {
    scratch s;
    BOOST_TEST_REQUIRE(tvvr({"info", source("netcdf/classic_4d.nc"), "--var", "temp"}, s.path / "info") == 0);
    const std::string i = slurp(s.path / "info");
    BOOST_TEST(i.find("format:   NetCDF classic") != std::string::npos, i);
    BOOST_TEST(i.find("variable: temp") != std::string::npos, i);
    BOOST_TEST(i.find("steps:    3") != std::string::npos, i);
    BOOST_TEST(i.find("sizes:    12 x 10 x 8") != std::string::npos, i);
    BOOST_TEST(i.find("type:     float") != std::string::npos, i);
    BOOST_TEST(i.find("spacing:  0.5 1 2") != std::string::npos, i);
    BOOST_TEST(i.find("origin:   1 -2 3.5") != std::string::npos, i);
    BOOST_TEST(i.find("time:     0 .. 0.75 (days since 2000-01-01 00:00:00)") != std::string::npos, i);
    BOOST_TEST_REQUIRE(tvvr({"info", source("pvd/flow.pvd")}, s.path / "info") == 0);
    const std::string p = slurp(s.path / "info");
    BOOST_TEST(p.find("format:   ParaView .pvd of VTK XML ImageData") != std::string::npos, p);
    BOOST_TEST(p.find("variable: rho") != std::string::npos, p);
    BOOST_TEST(p.find("time:     0 .. 0.75") != std::string::npos, p);
    BOOST_TEST(p.find("(from headers)") != std::string::npos, p);  // RangeMin/RangeMax of every step
}
