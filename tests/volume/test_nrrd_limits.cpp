// NRRD headers are never cut, wrapped or half-read: a field given twice, a header past the
// limit, a line skip past the end, a non-finite or zero spacing, min above max, a BOM are each
// refused with their own message; a data file name with spaces is a name.
#include <boost/test/unit_test.hpp>

#include <cmath>
#include <string>
#include <vector>

#include "common/error.hpp"
#include "support/temp_dir.hpp"
#include "volume/nrrd.hpp"
#include "volume/raw.hpp"
#include "volume/series.hpp"

using namespace tvvr;

namespace {

const std::string good = "NRRD0004\ntype: uint8\ndimension: 3\nsizes: 2 2 2\nencoding: raw\n";

std::string parse_error(const std::string& text) {
    try {
        parse_nrrd_header(text, "h.nhdr");
    } catch (const tvvr::error& e) {
        return e.what();
    }
    return "(no error)";
}

std::string open_error(const std::filesystem::path& p) {
    try {
        open_series({p.string()});
    } catch (const tvvr::error& e) {
        return e.what();
    }
    return "(no error)";
}

}  // namespace

BOOST_AUTO_TEST_SUITE(nrrd_limits)

BOOST_AUTO_TEST_CASE(a_field_given_twice_is_refused_whichever_spelling_it_uses) {
    const std::vector<std::pair<std::string, std::string>> table = {
        {good + "sizes: 4 4 4\n\n", "h.nhdr: field 'sizes': given twice (lines 4 and 6); it may appear once"},
        {good + "type: float\n\n", "field 'type': given twice"},
        {good + "byte skip: 0\nbyteskip: 4\n\n", "field 'byteskip': given twice"},
        {good + "data file: a.raw\ndatafile: b.raw\n", "field 'datafile': given twice"},
        {good + "min: 0\nmin: 1\n\n", "field 'min': given twice"},
    };
    for (const auto& [text, expect] : table) {
        const auto e = parse_error(text);
        BOOST_TEST(e.find(expect) != std::string::npos, "got '" << e << "', expected '" << expect << "'");
    }
}

BOOST_AUTO_TEST_CASE(spacings_and_directions_must_be_finite_and_non_zero) {
    const std::vector<std::pair<std::string, std::string>> table = {
        {"spacings: 1 inf 1\n", "field 'spacings': 'inf' is not a spacing"},
        {"spacings: 1 0 1\n", "field 'spacings': '0' is not a spacing"},
        {"space directions: (1,0,0) (0,inf,0) (0,0,1)\n", "field 'space directions': component 'inf' is not finite"},
        {"space directions: (1,0,0) (0,nan,0) (0,0,1)\n", "component 'nan' is not finite"},
        {"space directions: (1,0,0) (0,0,0) (0,0,1)\n", "vector (0,0,0) has length 0"},
        {"space directions: (1.5e308,1.5e308,0) (0,1,0) (0,0,1)\n", "has length infinity"},
        {"min: 5\nmax: 1\n", "field 'min': 5.000000 is above max 1.000000"},
        {"max: inf\n", "field 'max': 'inf' is not finite"},
    };
    for (const auto& [extra, expect] : table) {
        const auto e = parse_error(good + extra + "\n");
        BOOST_TEST(e.find(expect) != std::string::npos, "got '" << e << "', expected '" << expect << "'");
    }
    // what stays accepted: nan is the format's "unknown"; a negative spacing flips an axis, and
    // a long vector that squares past the double range still has its length
    auto h = parse_nrrd_header(good + "spacings: nan -2 0.5\n\n", "h");
    BOOST_TEST(h.spacing[0] == 1.0);
    BOOST_TEST(h.spacing[1] == 2.0);
    h = parse_nrrd_header(good + "space directions: (3e200,4e200,0) (0,1,0) (0,0,1)\nmin: nan\n\n", "h");
    BOOST_TEST(std::abs(h.spacing[0] / 5e200 - 1) < 1e-12, h.spacing[0]);
    BOOST_TEST(!h.min.has_value());
}

BOOST_AUTO_TEST_CASE(a_byte_order_mark_is_named) {
    const auto e = parse_error("\xEF\xBB\xBF" + good + "\n");
    BOOST_TEST(e.find("h.nhdr: starts with a UTF-8 byte-order mark (EF BB BF)") != std::string::npos, e);
}

BOOST_AUTO_TEST_CASE(a_data_file_name_with_spaces_is_one_name_and_a_numbered_pattern_is_refused) {
    test::temp_dir dir;
    dir.write("my data.raw", std::string(8, '\x07'));
    const auto p = dir.write("h.nhdr", good + "data file: my data.raw\n");
    const series s = open_series({p.string()});
    BOOST_TEST(s.steps[0].data.filename() == "my data.raw");
    BOOST_TEST((read_step(s, 0) == std::vector<std::byte>(8, std::byte{7})));
    const auto e = parse_error(good + "data file: slice%03d.raw 1 8 1\n");
    BOOST_TEST(e.find("lists and numbered patterns") != std::string::npos, e);
    BOOST_TEST(parse_error(good + "data file: LIST\n").find("lists and numbered") != std::string::npos);
}

BOOST_AUTO_TEST_CASE(a_header_longer_than_the_limit_is_refused_not_cut) {
    test::temp_dir dir;
    // The fields that matter come after 1 MiB of comments: a cut would lose 'encoding'.
    std::string text = "NRRD0004\ntype: uint8\ndimension: 3\nsizes: 2 2 2\n";
    while (text.size() <= max_nrrd_header_bytes) text += "# " + std::string(70, 'c') + "\n";
    text += "encoding: raw\ndata file: d.raw\n";
    dir.write("d.raw", std::string(8, '\0'));
    const auto e = open_error(dir.write("long.nhdr", text));
    BOOST_TEST(e.find("long.nhdr: the header is longer than the limit of 1048576 bytes") != std::string::npos, e);
    // and an attached header whose blank line is past the limit
    text.erase(text.rfind("data file"));
    const auto a = open_error(dir.write("long.nrrd", text + "\n" + std::string(8, '\0')));
    BOOST_TEST(a.find("long.nrrd: the header is longer than the limit") != std::string::npos, a);
}

BOOST_AUTO_TEST_CASE(a_line_skip_past_the_end_never_wraps_the_offset) {
    test::temp_dir dir;
    // No newline at all: the old reader took tellg() at end of file (-1) as the offset.
    dir.write("d.bin", std::string(8, 'x'));
    for (const std::string skip : {"line skip: 1\n", "line skip: 1\nbyte skip: 4\n", "line skip: 3\n"}) {
        const auto e = open_error(dir.write("h.nhdr", good + "data file: d.bin\n" + skip));
        BOOST_TEST(e.find("d.bin: field 'line skip': the file has fewer than") != std::string::npos, e);
    }
    // a byte skip past the end is reported against the file's size
    const auto b = open_error(dir.write("b.nhdr", good + "data file: d.bin\nbyte skip: 9223372036854775807\n"));
    BOOST_TEST(b.find("d.bin: has 8 bytes, but") != std::string::npos, b);
}

BOOST_AUTO_TEST_CASE(a_raw_name_that_follows_the_convention_says_what_is_wrong_with_it) {
    BOOST_TEST(raw_name_problem("a_8x8x8_complex.raw").find("the type 'complex' in the name is unknown") == 0u);
    BOOST_TEST(raw_name_problem("a_99999999x99999999x99999999_uint8.raw").find("the sizes 99999999x99999999x99999999 in the name") == 0u);
    BOOST_TEST(raw_name_problem("a_8x8x8_uint8.raw").empty());
    BOOST_TEST(raw_name_problem("holiday.raw").empty());
}

BOOST_AUTO_TEST_SUITE_END()
