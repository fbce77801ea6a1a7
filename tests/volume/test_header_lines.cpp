// The shared header rules (volume/header_lines.hpp) hold in every text-header format: NRRD,
// VisIt BOV and legacy VTK each refuse a header over the limit (and take one at it), name a
// byte-order mark, read CRLF as LF, refuse a key given twice naming both lines, and parse
// integers whole, without wrap. Plus every BOV and legacy VTK fuzz seed.
#include <boost/test/unit_test.hpp>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <functional>
#include <iterator>
#include <string>
#include <vector>

#include "common/error.hpp"
#include "support/temp_dir.hpp"
#include "volume/bov.hpp"
#include "volume/header_lines.hpp"
#include "volume/legacy_vtk.hpp"
#include "volume/nrrd.hpp"
#include "volume/series.hpp"

using namespace tvvr;

namespace {

const std::string nrrd_good = "NRRD0004\ntype: uint8\ndimension: 3\nsizes: 2 2 2\nencoding: raw\n";
const std::string bov_good = "DATA_FILE: d.dat\nDATA_SIZE: 2 2 2\nDATA_FORMAT: BYTE\n";
const std::string vtk_good = "# vtk DataFile Version 3.0\ntitle\nASCII\nDATASET STRUCTURED_POINTS\nDIMENSIONS 2 2 2\n"
                             "SPACING 1 1 1\nORIGIN 0 0 0\nPOINT_DATA 8\nSCALARS v unsigned_char\nLOOKUP_TABLE default\n"
                             "0 1 2 3 4 5 6 7\n";

legacy_vtk_layout parse_vtk(const std::string& text, const std::string& name) {
    auto read = [&](std::uint64_t off, std::uint64_t n) {
        std::vector<std::byte> b;
        if (off < text.size()) {
            const auto take = std::min<std::uint64_t>(n, text.size() - off);
            const auto* p = reinterpret_cast<const std::byte*>(text.data()) + off;
            b.assign(p, p + take);
        }
        return b;
    };
    return parse_legacy_vtk(read, text.size(), name);
}

// One parser per format, text in, nothing out but its error.
struct format {
    std::string name;
    std::function<void(const std::string&)> parse;
    std::string good;
    std::string comment;  // a line the format ignores (padding to a size)
    std::string twice;    // good + this gives a key twice
    std::string twice_message;
};

std::vector<format> formats() {
    return {
        {"NRRD", [](const std::string& t) { parse_nrrd_header(t + "\n", "h"); }, nrrd_good, "# ", "sizes: 4 4 4\n",
         "h: field 'sizes': given twice (lines 4 and 6); it may appear once"},
        {"BOV", [](const std::string& t) { parse_bov_header(t, "h"); }, bov_good, "# ", "DATA_SIZE: 2 2 3\n",
         "h: DATA_SIZE: given twice (lines 2 and 4); it may appear once"},
        // Legacy VTK has no comment lines; METADATA sections of any length are text it skips.
        {"legacy VTK", [](const std::string& t) { parse_vtk(t, "h"); }, vtk_good, "", "SCALARS v unsigned_char\nLOOKUP_TABLE default\n0 1 2 3 4 5 6 7\n",
         "h: array 'v': given twice (lines 9 and 12); it may appear once"},
    };
}

std::string error_of(const std::function<void()>& f) {
    try {
        f();
    } catch (const tvvr::error& e) {
        return e.what();
    }
    return "(no error)";
}

// `good` padded with comment lines (legacy VTK: a METADATA section) to exactly `bytes` bytes.
std::string padded(const format& f, std::size_t bytes) {
    const bool vtk = f.name == "legacy VTK";
    std::string text = f.good + (vtk ? "METADATA\n" : "");
    const std::size_t end = bytes - (vtk ? 1 : 0);  // VTK: the blank line that ends METADATA
    while (end - text.size() > 200) text += f.comment + std::string(78, 'c') + "\n";
    text += f.comment + std::string(end - text.size() - f.comment.size() - 1, 'c') + "\n";
    if (vtk) text += "\n";
    return text;
}

// Bytes of a format's good text that are data, not header lines (legacy VTK's ASCII values).
std::size_t data_bytes(const format& f) { return f.name == "legacy VTK" ? std::string("0 1 2 3 4 5 6 7").size() : 0; }

}  // namespace

BOOST_AUTO_TEST_SUITE(header_rules)

BOOST_AUTO_TEST_CASE(every_format_takes_a_header_at_the_limit_and_refuses_one_byte_more) {
    for (const auto& f : formats()) BOOST_TEST_CONTEXT(f.name) {
        // NRRD's blank line (added by the parser's caller here) counts: the text is one byte short.
        // Legacy VTK's values between its lines are not header text.
        const std::size_t at = max_header_bytes - (f.name == "NRRD" ? 1 : 0) + data_bytes(f);
        const std::string ok = padded(f, at);
        BOOST_TEST(ok.size() == at);
        BOOST_TEST(error_of([&] { f.parse(ok); }) == "(no error)");
        const std::string over = padded(f, at + 1);
        BOOST_TEST(error_of([&] { f.parse(over); }) == "h: the header is longer than the limit of 1048576 bytes");
    }
}

BOOST_AUTO_TEST_CASE(every_format_names_a_byte_order_mark) {
    for (const auto& f : formats()) BOOST_TEST_CONTEXT(f.name) {
        const std::string what = f.name == "NRRD" ? "a NRRD header" : f.name == "BOV" ? "a BOV header" : "a legacy VTK header";
        BOOST_TEST(error_of([&] { f.parse("\xEF\xBB\xBF" + f.good); }) ==
                   "h: starts with a UTF-8 byte-order mark (EF BB BF), invisible in most editors; " + what +
                       " is plain ASCII: save it without the mark");
        BOOST_TEST(error_of([&] { f.parse("\xFE\xFF" + f.good); }).find("h: starts with a UTF-16 byte-order mark (FE FF)") == 0u);
    }
}

BOOST_AUTO_TEST_CASE(every_format_reads_crlf_as_lf_and_refuses_a_key_given_twice_naming_both_lines) {
    for (const auto& f : formats()) BOOST_TEST_CONTEXT(f.name) {
        std::string crlf;
        for (char c : f.good) crlf += c == '\n' ? std::string("\r\n") : std::string(1, c);
        BOOST_TEST(error_of([&] { f.parse(crlf); }) == "(no error)");
        BOOST_TEST(error_of([&] { f.parse(f.good + f.twice); }) == f.twice_message);
    }
    // the values CRLF leaves are the same
    std::string crlf;
    for (char c : bov_good + "TIME: 2.5\n") crlf += c == '\n' ? std::string("\r\n") : std::string(1, c);
    const bov_header b = parse_bov_header(crlf, "h");
    BOOST_TEST(b.data_file == "d.dat");
    BOOST_TEST(*b.time == 2.5);
    // NRRD's two spellings of one field, legacy VTK's two names of SPACING
    BOOST_TEST(error_of([&] { parse_nrrd_header(nrrd_good + "byte skip: 0\nbyteskip: 4\n\n", "h"); }) ==
               "h: field 'byteskip': given twice (lines 6 and 7); it may appear once");
    std::string vtk = vtk_good;
    vtk.insert(vtk.find("ORIGIN"), "ASPECT_RATIO 2 2 2\n");
    BOOST_TEST(error_of([&] { parse_vtk(vtk, "h"); }) == "h: ASPECT_RATIO: given twice (lines 6 and 7); it may appear once");
}

BOOST_AUTO_TEST_CASE(integers_are_whole_tokens_that_never_wrap) {
    BOOST_TEST(header_integer("-9223372036854775808", "w") == std::numeric_limits<std::int64_t>::min());
    BOOST_TEST(header_integer("9223372036854775807", "w") == std::numeric_limits<std::int64_t>::max());
    BOOST_TEST(error_of([] { header_integer("9223372036854775808", "w"); }) == "w: '9223372036854775808' is out of range (64-bit integers)");
    BOOST_TEST(error_of([] { header_integer("18446744073709551615", "w"); }) == "w: '18446744073709551615' is out of range (64-bit integers)");
    for (const char* t : {"", "12x", "+1", "1.0", "0x10", " 1", "1e3"})
        BOOST_TEST(error_of([&] { header_integer(t, "w"); }) == "w: expected an integer, got '" + std::string(t) + "'", t);
    BOOST_TEST(error_of([] { header_integer("65", 1, 64, "w"); }) == "w: must be 1..64, got 65");
    BOOST_TEST(error_of([] { header_number("1e999", "w"); }) == "w: '1e999' is out of range (double precision)");
    BOOST_TEST(error_of([] { header_number("1.5.", "w"); }) == "w: expected a number, got '1.5.'");
    BOOST_TEST(checked_step_bytes({4, 5, 6}, 4, "w") == 480u);
    BOOST_TEST(error_of([] { checked_step_bytes({std::int64_t{1} << 31, std::int64_t{1} << 31, 4}, 1, "w"); }) ==
               "w: the voxel count overflows 64 bits");
    BOOST_TEST(error_of([] { checked_step_bytes({4096, 4096, 4097}, 1024, "w"); }) ==
               "w: asks for 70385924046848 bytes per step, more than the limit of 68719476736");
    // through each format
    BOOST_TEST(error_of([] { parse_nrrd_header(nrrd_good + "byte skip: 99999999999999999999\n\n", "h"); }) ==
               "h: field 'byte skip': '99999999999999999999' is out of range (64-bit integers)");
    BOOST_TEST(error_of([] { parse_bov_header(bov_good + "BYTE_OFFSET: 12abc\n", "h"); }) == "h: BYTE_OFFSET: expected an integer, got '12abc'");
    BOOST_TEST(error_of([] { parse_bov_header(bov_good + "DATA_COMPONENTS: 4294967297\n", "h"); }) == "h: DATA_COMPONENTS: must be 1..64, got 4294967297");
    std::string vtk = vtk_good;
    vtk.replace(vtk.find("POINT_DATA 8"), 12, "POINT_DATA -8");
    BOOST_TEST(error_of([&] { parse_vtk(vtk, "h"); }) == "h: line 8: POINT_DATA: -8 is out of range");
}

BOOST_AUTO_TEST_CASE(a_bov_data_file_name_with_spaces_is_one_name) {
    test::temp_dir dir;
    dir.write("my data.dat", std::string(8, '\x05'));
    const auto p = dir.write("h.bov", "DATA_FILE: my data.dat\nDATA_SIZE: 2 2 2\nDATA_FORMAT: BYTE\n");
    const series s = open_series({p.string()});
    BOOST_TEST(s.steps[0].data.filename() == "my data.dat");
    BOOST_TEST((read_step(s, 0) == std::vector<std::byte>(8, std::byte{5})));
}

BOOST_AUTO_TEST_CASE(every_bov_and_legacy_vtk_fuzz_seed_parses_consistently_or_gives_a_named_error) {
    // fuzz/corpus/{bov,legacy_vtk}/: the seeds of fuzz/fuzz_bov.cpp and fuzz/fuzz_legacy_vtk.cpp,
    // one per parser limit, and any input either ever crashed on.
    const char* src = std::getenv("TVVR_SOURCE_DIR");
    BOOST_TEST_REQUIRE(src != nullptr);
    for (const std::string kind : {"bov", "legacy_vtk"}) BOOST_TEST_CONTEXT(kind) {
        int parsed = 0, refused = 0;
        for (const auto& e : std::filesystem::directory_iterator(std::filesystem::path(src) / "fuzz/corpus" / kind)) {
            std::ifstream in(e.path(), std::ios::binary);
            const std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
            try {
                if (kind == "bov") {
                    const bov_header h = parse_bov_header(text, "seed");
                    BOOST_TEST((h.dims.x >= 1 && h.dims.y >= 1 && h.dims.z >= 1), e.path());
                    BOOST_TEST(!h.data_file.empty(), e.path());
                } else {
                    const legacy_vtk_layout l = parse_vtk(text, "seed");
                    BOOST_TEST(!l.arrays.empty(), e.path());
                    for (const auto& a : l.arrays) BOOST_TEST(a.offset + a.length <= text.size(), e.path());
                }
                ++parsed;
            } catch (const tvvr::error& err) {
                BOOST_TEST(std::string(err.what()).rfind("seed: ", 0) == 0u, err.what());
                ++refused;
            }
        }
        BOOST_TEST(parsed >= 1);
        BOOST_TEST(refused >= 5);
    }
}

BOOST_AUTO_TEST_SUITE_END()
