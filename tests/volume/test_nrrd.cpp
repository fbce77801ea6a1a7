// NRRD headers: every malformed header fails with its own message; data round-trip exactly.
#include <boost/test/unit_test.hpp>

#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <string>
#include <vector>

#include "common/error.hpp"
#include "support/temp_dir.hpp"
#include "volume/nrrd.hpp"
#include "volume/raw.hpp"
#include "volume/series.hpp"
#include "volume/synth.hpp"

using namespace tvvr;

namespace {

std::string header(const std::string& body) { return "NRRD0004\n" + body + "\n"; }
const std::string good = "type: float\ndimension: 3\nsizes: 4 5 6\nencoding: raw\nendian: little\n";

std::string error_of(const std::string& text) {
    try {
        parse_nrrd_header(text, "h.nhdr");
    } catch (const tvvr::error& e) {
        return e.what();
    }
    return "(no error)";
}

}  // namespace

BOOST_AUTO_TEST_SUITE(nrrd)

BOOST_AUTO_TEST_CASE(a_well_formed_header_gives_sizes_type_spacing_and_range) {
    const auto h = parse_nrrd_header(header(good + "spacings: 1 2 0.5\nmin: -1\nmax: 3\n# comment\nkey:=value\n"), "h");
    BOOST_TEST((h.dims == (dims3{4, 5, 6})));
    BOOST_TEST((h.type == scalar_type::f32));
    BOOST_TEST(h.spacing[1] == 2.0);
    BOOST_TEST(*h.min == -1.0);
    BOOST_TEST(*h.max == 3.0);
    BOOST_TEST(h.voxel_bytes() == 4u * 5 * 6 * 4);
}

BOOST_AUTO_TEST_CASE(space_directions_give_spacing_as_vector_lengths) {
    const auto h = parse_nrrd_header(
        header("type: uchar\ndimension: 3\nsizes: 2 2 2\nencoding: raw\nspace directions: (3,4,0) (0,2,0) (0,0,1)\n"), "h");
    BOOST_TEST(h.spacing[0] == 5.0);
    BOOST_TEST(h.spacing[1] == 2.0);
}

BOOST_AUTO_TEST_CASE(every_malformed_header_names_its_field_and_problem) {
    struct bad {
        std::string text, expect;
    };
    const std::vector<bad> table = {
        {"", "not a NRRD file"},
        {"NRRX0004\n" + good + "\n", "not a NRRD file"},
        {header("type: float\nsizes: 4 5 6\nencoding: raw\nendian: little\n"), "'dimension': missing"},
        {header("type: float\ndimension: 5\nsizes: 4 5 6 7 8\nencoding: raw\nendian: little\n"), "only 3-dimensional volumes (and 4-D, time last)"},
        {header("type: float\ndimension: 4\nsizes: 4 5 6\nencoding: raw\nendian: little\n"), "expected 4 values, got 3"},
        {header("type: float\ndimension: 3\nencoding: raw\nendian: little\n"), "'sizes': missing"},
        {header("type: float\ndimension: 3\nsizes: 4 5\nencoding: raw\nendian: little\n"), "expected 3 values, got 2"},
        {header("type: float\ndimension: 3\nsizes: 4 0 6\nencoding: raw\nendian: little\n"), "at least 1, got 0"},
        {header("type: float\ndimension: 3\nsizes: 4 5x 6\nencoding: raw\nendian: little\n"), "expected an integer, got '5x'"},
        {header("dimension: 3\nsizes: 4 5 6\nencoding: raw\nendian: little\n"), "'type': missing"},
        {header("type: complex\ndimension: 3\nsizes: 4 5 6\nencoding: raw\nendian: little\n"), "unsupported type 'complex'"},
        {header("type: float\ndimension: 3\nsizes: 4 5 6\nendian: little\n"), "'encoding': missing"},
        {header("type: float\ndimension: 3\nsizes: 4 5 6\nencoding: bzip2\nendian: little\n"), "unsupported encoding 'bzip2'"},
        {header("type: ushort\ndimension: 3\nsizes: 4 5 6\nencoding: raw\n"), "'endian': missing"},
        {header("type: float\ndimension: 3\nsizes: 4 5 6\nencoding: raw\nendian: middle\n"), "expected little or big"},
        {header(good + "spacings: 1 1\n"), "'spacings': expected 3 values"},
        {header(good + "spacings: 1 one 1\n"), "expected a number, got 'one'"},
        {header(good + "space directions: (1,0,0) (0,1) (0,0,1)\n"), "3 components per vector"},
        {header(good + "space directions: (1,0,0) none (0,0,1)\n"), "'none' for a spatial axis"},
        {header(good + "byte skip: -2\n"), "'byte skip': must be -1 or at least 0"},
        {header(good + "line skip: -1\n"), "'line skip': must be at least 0"},
        {header(good + "data file: LIST\n"), "lists and numbered patterns"},
        {header(good + "this line has no colon\n"), "line 7: expected 'field: value'"},
        {header(good + "min: low\n"), "'min': expected a number"},
        {header("type: float\ndimension: 3\nsizes: 100000 100000 100000\nencoding: raw\nendian: little\n"),
         "asks for 4000000000000000 bytes"},
        {header("type: double\ndimension: 3\nsizes: 4294967296 4294967296 2\nencoding: raw\nendian: little\n"),
         "overflows 64 bits"},
        {"NRRD0004\n" + good, "names no 'data file' and has no blank line"},
        {header("type: float\ndimension: 3\nsizes: 4 5 6\nencoding: gzip\nendian: little\nbyte skip: -1\n"), "-1 is only allowed with raw"},
    };
    BOOST_TEST(table.size() >= 15u);
    for (const auto& b : table) {
        const std::string e = error_of(b.text);
        BOOST_TEST_INFO("header: " << b.text);
        BOOST_TEST(e.find(b.expect) != std::string::npos, "got '" << e << "', expected '" << b.expect << "'");
        BOOST_TEST(e.find("h.nhdr") != std::string::npos, "the message names the file: " << e);
    }
}

BOOST_AUTO_TEST_CASE(gzip_attached_big_endian_and_detached_files_read_back_the_same_voxels) {
    test::temp_dir dir;
    const dims3 d{9, 7, 5};
    for (auto t : {scalar_type::u8, scalar_type::u16, scalar_type::f32}) {
        const auto v = synth_step(d, t, 1, 3);
        int k = 0;
        for (auto enc : {nrrd_encoding::raw, nrrd_encoding::gzip})
            for (bool big : {false, true})
                for (bool detached : {false, true}) {
                    nrrd_write_options o;
                    o.enc = enc;
                    o.big_endian = big;
                    o.detached = detached;
                    const auto p = dir / ("v" + std::to_string(static_cast<int>(t)) + "_" + std::to_string(k++) +
                                          (detached ? ".nhdr" : ".nrrd"));
                    write_nrrd(p, d, t, v, o);
                    const series s = open_series({p.string()});
                    BOOST_TEST_INFO(p.string());
                    BOOST_TEST(s.size() == 1);
                    BOOST_TEST(s.steps[0].big_endian == (big && scalar_size(t) > 1));
                    BOOST_TEST((read_step(s, 0) == v));
                }
    }
}

BOOST_AUTO_TEST_CASE(byte_skip_and_line_skip_find_the_data_in_a_detached_file) {
    test::temp_dir dir;
    std::string data = "first line\nsecond\nXYZ";
    for (int i = 0; i < 8; ++i) data.push_back(static_cast<char>(i + 1));
    dir.write("d.bin", data);
    dir.write("h.nhdr", "NRRD0004\ntype: uint8\ndimension: 3\nsizes: 2 2 2\nencoding: raw\n"
                        "data file: d.bin\nline skip: 2\nbyte skip: 3\n");
    const series s = open_series({(dir / "h.nhdr").string()});
    const auto v = read_step(s, 0);
    BOOST_REQUIRE(v.size() == 8u);
    for (int i = 0; i < 8; ++i) BOOST_TEST(std::to_integer<int>(v[static_cast<std::size_t>(i)]) == i + 1);
    dir.write("h2.nhdr", "NRRD0004\ntype: uint8\ndimension: 3\nsizes: 2 2 2\nencoding: raw\ndata file: d.bin\nbyte skip: -1\n");
    BOOST_TEST((read_step(open_series({(dir / "h2.nhdr").string()}), 0) == v));
}

BOOST_AUTO_TEST_CASE(a_data_file_shorter_than_the_header_says_is_an_error_naming_it) {
    test::temp_dir dir;
    dir.write("d.raw", std::string(100, 'x'));
    dir.write("h.nhdr", "NRRD0004\ntype: uint8\ndimension: 3\nsizes: 8 8 8\nencoding: raw\ndata file: d.raw\n");
    try {
        open_series({(dir / "h.nhdr").string()});
        BOOST_FAIL("no error");
    } catch (const tvvr::error& e) {
        BOOST_TEST(std::string(e.what()).find("d.raw: has 100 bytes") != std::string::npos, e.what());
    }
}

BOOST_AUTO_TEST_CASE(raw_names_follow_the_open_scivis_convention) {
    auto r = parse_raw_name("skull_256x256x128_uint8.raw");
    BOOST_REQUIRE(r.has_value());
    BOOST_TEST((r->dims == (dims3{256, 256, 128})));
    BOOST_TEST((r->type == scalar_type::u8));
    BOOST_TEST((parse_raw_name("vortex_64x64x64_float32.raw")->type == scalar_type::f32));
    BOOST_TEST(!parse_raw_name("skull.raw").has_value());
    BOOST_TEST(!parse_raw_name("skull_256x256_uint8.raw").has_value());
    BOOST_TEST(!parse_raw_name("skull_256x256x256_complex.raw").has_value());

    test::temp_dir dir;
    const dims3 d{4, 3, 2};
    const auto v = synth_step(d, scalar_type::u16, 0, 1);
    dir.write("a_4x3x2_uint16.raw", std::string(reinterpret_cast<const char*>(v.data()), v.size()));
    const series s = open_series({dir.path().string()});
    BOOST_TEST((s.dims == d));
    BOOST_TEST((read_step(s, 0) == v));
    dir.write("b.raw", std::string(reinterpret_cast<const char*>(v.data()), v.size()));
    raw_options o;
    o.dims = d;
    o.type = scalar_type::u16;
    BOOST_TEST((read_step(open_series({(dir / "b.raw").string()}, o), 0) == v));
    BOOST_CHECK_THROW(open_series({(dir / "b.raw").string()}), tvvr::error);
}

BOOST_AUTO_TEST_CASE(every_fuzz_seed_parses_to_a_consistent_header_or_a_named_error) {
    // fuzz/corpus/nrrd/: the seeds of fuzz/fuzz_nrrd.cpp, and any input it ever crashed on.
    const char* src = std::getenv("TVVR_SOURCE_DIR");
    BOOST_TEST_REQUIRE(src != nullptr);
    int parsed = 0, refused = 0;
    for (const auto& e : std::filesystem::directory_iterator(std::filesystem::path(src) / "fuzz/corpus/nrrd")) {
        std::ifstream in(e.path(), std::ios::binary);
        const std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
        try {
            const nrrd_header h = parse_nrrd_header(text, "seed");
            BOOST_TEST((h.dims.x >= 1 && h.dims.y >= 1 && h.dims.z >= 1), e.path());
            BOOST_TEST(h.voxel_bytes() <= max_step_bytes, e.path());
            BOOST_TEST(h.header_bytes <= text.size(), e.path());
            ++parsed;
        } catch (const tvvr::error& err) {
            BOOST_TEST(std::string(err.what()).rfind("seed", 0) == 0u, err.what());
            ++refused;
        }
    }
    BOOST_TEST(parsed >= 4);
    BOOST_TEST(refused >= 4);
}

BOOST_AUTO_TEST_SUITE_END()
