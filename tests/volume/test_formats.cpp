// Every format reader against the NRRD of the same array, bit for bit, on the fixtures that
// the formats' own tools wrote (tests/data/formats/make_fixtures.py); times as written.
#include <boost/test/unit_test.hpp>

#include <cstdlib>
#include <filesystem>
#include <string>
#include <variant>
#include <vector>

#include "common/error.hpp"
#include "volume/series.hpp"

using namespace tvvr;
namespace fs = std::filesystem;

namespace {

std::string data(const std::string& rel) {
    const char* src = std::getenv("TVVR_SOURCE_DIR");
    BOOST_TEST_REQUIRE(src != nullptr);
    return (fs::path(src) / "tests/data/formats" / rel).string();
}

const std::vector<std::string> types = {"int8", "uint8", "int16", "uint16", "int32", "uint32", "float", "double"};
const std::vector<double> times = {0.0, 0.25, 0.75};

std::vector<std::byte> ref(const std::string& type, int step) {
    const series r = open_series({data("ref/" + type + "_" + std::to_string(step) + ".nrrd")});
    return read_step(r, 0);
}

series open(const std::vector<std::string>& in, const std::string& var = {}) {
    raw_options o;
    o.variable = var;
    return open_series(in, o);
}

// Every step of `s` equals the reference steps of `type`, first..first+n.
void same_voxels(const series& s, const std::string& type, int steps = 3) {
    BOOST_TEST_REQUIRE(s.size() == steps);
    BOOST_TEST(s.dims.x == 12);
    BOOST_TEST(s.dims.y == 10);
    BOOST_TEST(s.dims.z == 8);
    BOOST_TEST(std::string(scalar_name(s.type)) == type);
    for (int i = 0; i < steps; ++i) {
        const auto got = read_step(s, i), want = ref(type, i);
        BOOST_TEST_REQUIRE(got.size() == want.size());
        BOOST_TEST((got == want), "step " << i << " of " << s.steps[static_cast<std::size_t>(i)].source);
    }
}

void same_geometry(const series& s) {
    BOOST_TEST(s.spacing[0] == 0.5);
    BOOST_TEST(s.spacing[1] == 1.0);
    BOOST_TEST(s.spacing[2] == 2.0);
    BOOST_TEST(s.origin[0] == 1.0);
    BOOST_TEST(s.origin[1] == -2.0);
    BOOST_TEST(s.origin[2] == 3.5);
}

void same_times(const series& s) {
    for (int i = 0; i < s.size(); ++i) {
        BOOST_TEST_REQUIRE(s.time_of(i).has_value());
        BOOST_TEST(*s.time_of(i) == times[static_cast<std::size_t>(i)]);
    }
}

std::string what_of(const std::vector<std::string>& in, const std::string& var = {}) {
    try {
        open(in, var);
    } catch (const tvvr::error& e) {
        return e.what();
    }
    return "(no error)";
}

}  // namespace

BOOST_AUTO_TEST_CASE(vti_every_layout_vtk_writes_reads_the_same_voxels) {
    int files = 0;
    for (const auto& e : fs::directory_iterator(data("vti"))) {
        const auto n = e.path().filename().string();
        if (n.rfind("binary", 0) != 0 && n.rfind("appended", 0) != 0 && n != "ascii.vti") continue;
        BOOST_TEST_CONTEXT(n) {
            const series s = open({e.path().string()});
            same_voxels(s, "float", 1);
            same_geometry(s);
            BOOST_TEST(s.variable == "rho");
            BOOST_TEST_REQUIRE(s.header_range.has_value());  // RangeMin/RangeMax
            ++files;
        }
    }
    BOOST_TEST(files == 25);
}

BOOST_AUTO_TEST_CASE(vti_every_scalar_type_in_both_byte_orders) {
    for (const auto& t : types)
        for (const std::string suffix : {"", "_be"}) BOOST_TEST_CONTEXT(t + suffix) {
            same_voxels(open({data("vti/type_" + t + suffix + ".vti")}), t, 1);
        }
}

BOOST_AUTO_TEST_CASE(vti_var_picks_an_array_a_component_or_the_magnitude) {
    const std::string f = data("vti/multi.vti");
    same_voxels(open({f}), "float", 1);  // the active scalars: rho
    same_voxels(open({f}, "rho"), "float", 1);
    same_voxels(open({f}, "velocity:0"), "float", 1);
    // velocity = (rho, 2 rho, -rho): component 1 is 2 rho, the magnitude sqrt(6) rho.
    const auto rho = ref("float", 0);
    const auto c1 = read_step(open({f}, "velocity:1"), 0);
    const auto mag = read_step(open({f}, "velocity:magnitude"), 0);
    BOOST_TEST_REQUIRE(c1.size() == rho.size());
    BOOST_TEST_REQUIRE(mag.size() == rho.size());
    const auto* r = reinterpret_cast<const float*>(rho.data());
    const auto* a = reinterpret_cast<const float*>(c1.data());
    const auto* m = reinterpret_cast<const float*>(mag.data());
    for (std::size_t i = 0; i < rho.size() / 4; ++i) {
        BOOST_TEST(a[i] == 2 * r[i]);
        BOOST_TEST(std::abs(m[i] - std::sqrt(6.0f) * r[i]) <= 1e-5f * (1 + r[i]));
    }
    BOOST_TEST(what_of({f}, "velocity").find("has 3 components; choose one with --var velocity:N") != std::string::npos);
    BOOST_TEST(what_of({f}, "velocity:3").find("has 3 components, --var asks for component 3") != std::string::npos);
    BOOST_TEST(what_of({f}, "pressure").find("no point data array 'pressure' (it has: velocity, rho)") != std::string::npos);
}

BOOST_AUTO_TEST_CASE(pvd_and_vti_series_order_steps_by_time_and_carry_it) {
    for (const std::string c : {"pvd/flow.pvd", "pvd/flow.vti.series"}) BOOST_TEST_CONTEXT(c) {
        const series s = open({data(c)});
        same_voxels(s, "float");
        same_geometry(s);
        same_times(s);
    }
}

BOOST_AUTO_TEST_CASE(legacy_vtk_binary_and_ascii) {
    for (const std::string g : {"legacy/bin_*.vtk", "legacy/ascii_*.vtk"}) BOOST_TEST_CONTEXT(g) {
        const series s = open({data(g)});
        same_voxels(s, "float");
        same_geometry(s);
    }
    for (const std::string t : {"uint8", "int16", "double"}) same_voxels(open({data("legacy/type_" + t + ".vtk")}), t, 1);
    const std::string two = data("legacy/two_arrays.vtk");
    BOOST_TEST(read_step(open({two}, "rho"), 0) == ref("float", 0));
    BOOST_TEST(read_step(open({two}, "pressure"), 0) == ref("float", 1));
    BOOST_TEST(what_of({two}, "nope").find("no point data array 'nope' (it has: pressure, rho)") != std::string::npos);
}

BOOST_AUTO_TEST_CASE(netcdf_4d_classic_and_netcdf4_with_time_and_units) {
    const series c = open({data("netcdf/classic_4d.nc")}, "temp");
    same_voxels(c, "float");
    same_geometry(c);
    same_times(c);
    BOOST_TEST(c.time_units == "days since 2000-01-01 00:00:00");
    BOOST_TEST(c.format == "NetCDF classic");
    const series n = open({data("netcdf/nc4_4d.nc")}, "temp");
    same_voxels(n, "int16");
    same_times(n);
    BOOST_TEST(n.format == "NetCDF-4");
    // Two variables fit: without --var the error lists them.
    const auto e = what_of({data("netcdf/classic_4d.nc")});
    BOOST_TEST(e.find("give the variable with --var NAME") != std::string::npos, e);
    BOOST_TEST(e.find("temp(time=3,z=8,y=10,x=12)") != std::string::npos, e);
    BOOST_TEST(e.find("salt(") != std::string::npos, e);
    BOOST_TEST(what_of({data("netcdf/classic_4d.nc")}, "x").find("no variable 'x' of 3 dimensions") != std::string::npos);
}

BOOST_AUTO_TEST_CASE(netcdf_a_directory_of_3d_files_with_a_time_each) {
    const series s = open({data("netcdf/per_file")});
    same_voxels(s, "double");
    same_times(s);
    BOOST_TEST(s.variable == "density");
    BOOST_TEST(s.time_units == "seconds since 2020-01-01");
}

BOOST_AUTO_TEST_CASE(hdf5_contiguous_per_file_chunked_4d_and_big_endian) {
    const series s = open({data("hdf5/per_file")}, "/fields/density");
    same_voxels(s, "float");
    same_geometry(s);
    same_times(s);
    BOOST_TEST(std::holds_alternative<raw_bytes>(s.steps[0].enc));  // contiguous: a plain read at H5Dget_offset
    const series c = open({data("hdf5/chunked_4d.h5")});
    same_voxels(c, "uint16");
    same_times(c);
    BOOST_TEST(std::holds_alternative<hdf5_dataset>(c.steps[0].enc));
    same_voxels(open({data("hdf5/big_endian.h5")}), "int16", 1);
    const auto e = what_of({data("hdf5/per_file")});
    BOOST_TEST(e.find("give the dataset with --var /path") != std::string::npos, e);
    BOOST_TEST(e.find("/fields/density (8x10x12)") != std::string::npos, e);
    BOOST_TEST(what_of({data("hdf5/per_file")}, "/fields/nope").find("no 3-D or 4-D numeric dataset /fields/nope") !=
               std::string::npos);
}

BOOST_AUTO_TEST_CASE(bov_both_byte_orders_with_times_and_brick_geometry) {
    const series s = open({data("bov")});
    same_voxels(s, "float");
    same_geometry(s);
    same_times(s);
    BOOST_TEST(s.variable == "rho");
}

BOOST_AUTO_TEST_CASE(nrrd_4d_with_time_last) {
    const series s = open({data("nrrd4d/flow.nrrd")});
    same_voxels(s, "float");
    for (int i = 0; i < 3; ++i) BOOST_TEST(*s.time_of(i) == 0.25 * i);  // axis min 0, spacing 0.25
    // Without `kinds: ... time`, the last axis is time only when --time-axis says so.
    BOOST_TEST(what_of({data("nrrd4d/no_kinds.nrrd")}).find("needs 'time' as the kind of its last axis (or --time-axis)") !=
               std::string::npos);
    raw_options o;
    o.time_axis = true;
    same_voxels(open_series({data("nrrd4d/no_kinds.nrrd")}, o), "float");
}

BOOST_AUTO_TEST_CASE(every_vti_fuzz_seed_reads_to_its_voxels_or_a_named_error) {
    // fuzz/corpus/vti/: the seeds of fuzz/fuzz_vti.cpp (and any input it ever failed on); the
    // same oracle as the target's: voxels of the series' size, or one tvvr::error naming the file.
    const char* src = std::getenv("TVVR_SOURCE_DIR");
    BOOST_TEST_REQUIRE(src != nullptr);
    int seeds = 0, read = 0;
    for (const auto& e : fs::directory_iterator(fs::path(src) / "fuzz/corpus/vti")) {
        ++seeds;
        BOOST_TEST_CONTEXT(e.path().filename()) {
            try {
                const series s = open({e.path().string()});
                BOOST_TEST(read_step(s, 0).size() == s.voxel_bytes());
                ++read;
            } catch (const tvvr::error& x) {
                BOOST_TEST(std::string(x.what()).find(e.path().filename().string()) != std::string::npos, x.what());
            }
        }
    }
    BOOST_TEST(seeds >= 10);
    BOOST_TEST(read >= 8);  // the seeds are mostly valid files, from which the fuzzer mutates
}

BOOST_AUTO_TEST_CASE(vti_the_first_of_two_arrays_of_one_name_and_crlf_text_read_as_written) {
    // fuzz/corpus/vti/two_arrays_one_name_crlf.vti: values 0..7 (CRLF), then 'a' again with 9s.
    const char* src = std::getenv("TVVR_SOURCE_DIR");
    BOOST_TEST_REQUIRE(src != nullptr);
    const series s = open({(fs::path(src) / "fuzz/corpus/vti/two_arrays_one_name_crlf.vti").string()});
    const auto v = read_step(s, 0);
    BOOST_REQUIRE(v.size() == 8u);
    for (std::size_t i = 0; i < 8; ++i) BOOST_TEST(static_cast<int>(v[i]) == static_cast<int>(i));
    // With CRLF the first array's text as written is longer than pugixml's LF value: its range
    // runs to the element's end.
    BOOST_TEST(s.steps[0].length == std::string("\r\n0 1 2 3\r\n4 5 6 7\r\n").size());
}
