// Bad options and the control files they name, through the real tvvr binary: --var, --spacing,
// --origin, -P, -L, --image, --step, --readahead, --range, --io-bandwidth, --dims, --type, unknown
// options, and transfer functions and camera paths that are malformed, FIFOs or nested without
// bound. One line each (bad_inputs.hpp says what else each case must hold).
#include <boost/test/unit_test.hpp>

#include <sys/stat.h>

#include <string>
#include <utility>
#include <vector>

#include "bad_inputs.hpp"

using namespace tvvr::test::bad_inputs;

namespace {

std::vector<bad_case> option_cases() {
    struct file_case {
        std::string file;
        std::vector<std::string> expect;
    };
    std::vector<bad_case> cases;
    // A wrong --var: the message names the file and what it holds.
    const std::vector<std::pair<std::vector<std::string>, std::string>> vars = {
        {{"fmt_two_vars.nc", "--var", "pressure"}, "fmt_two_vars.nc: no variable 'pressure' of 3 dimensions, or 4 with time first (variables that fit: temp("},
        {{"fmt_two_sets.h5", "--var", "/nope"}, "fmt_two_sets.h5: no 3-D or 4-D numeric dataset /nope (its 3-D/4-D datasets: /fields/density"},
        {{"fmt_step.vti", "--var", "velocity"}, "fmt_step.vti: no point data array 'velocity' (it has: rho)"},
        {{"fmt_step.vti", "--var", "rho:2"}, "fmt_step.vti: array 'rho': has 1 component, --var asks for component 2"},
        {{"fmt_step.vti", "--var", "rho:x"}, "--var rho:x: expected NAME, NAME:N (a component, from 0) or NAME:magnitude"},
        // --var on a format that holds one unnamed volume was ignored without a word (issue 27).
        {{"good.nrrd", "--var", "rho"}, "tvvr: good.nrrd: --var rho: a NRRD file holds one unnamed volume (--var chooses an array, variable or dataset of VTK, NetCDF, HDF5 and BOV files)\n"},
        {{"raw_short_8x8x8_uint8.raw", "--var", "rho"}, "tvvr: raw_short_8x8x8_uint8.raw: --var rho: a raw file holds one unnamed volume"},
    };
    // --spacing and --origin: malformed is a usage error; one the renderer cannot hold names the file.
    const std::vector<std::pair<std::vector<std::string>, std::string>> geometry = {
        {{"good.nrrd", "--spacing", "0,1,1"}, "tvvr: --spacing 0,1,1: each spacing must be positive"},
        {{"good.nrrd", "--spacing", "1,1"}, "tvvr: --spacing 1,1: expected X,Y,Z"},
        {{"good.nrrd", "--origin", "1,2,inf"}, "tvvr: --origin 1,2,inf: expected X,Y,Z (three finite numbers)"},
        {{"good.nrrd", "--spacing", "1e200,1,1"}, "tvvr: good.nrrd (with spacing 1e+200 1 1): spacing 1e+200 1 1: the renderer's float coordinates hold spacings from 1e-30 to 1e+30\n"},
        {{"good.nrrd", "--origin", "1e29,0,0"}, "tvvr: good.nrrd (with origin 1e+29 0 0): origin 1e+29 0 0 lies 1e+29 voxels from 0: beyond 1e12"},
    };
    for (const auto& [a, e] : geometry) {
        std::vector<std::string> args = {"render", a[0], "-o", "OUT", "-q", "-P", "2"};
        args.insert(args.end(), a.begin() + 1, a.end());
        cases.push_back({a[0] + " " + a[1] + " " + a[2], args, {e}, {}});
    }
    for (const auto& [a, e] : vars) {
        std::vector<std::string> args = {"render", a[0], "-o", "OUT", "-q", "-P", "2"};
        args.insert(args.end(), a.begin() + 1, a.end());
        cases.push_back({a[0] + " " + a[2], args, {e}, {}});
    }

    // Transfer functions, with a good volume.
    const std::vector<file_case> tfs = {
        {"tf_not_json.json", {"tf_not_json.json: not valid JSON"}},
        {"tf_no_rgbpoints.json", {"tf_no_rgbpoints.json: not a ParaView colour map: no \"RGBPoints\""}},
        {"tf_ragged.json", {"tf_ragged.json: \"RGBPoints\" has 6 numbers"}},
        {"tf_colour_above_one.json", {"tf_colour_above_one.json: \"RGBPoints\": colour component 6.05", "outside [0, 1]"}},
        {"tf_decreasing.json", {"tf_decreasing.json: \"RGBPoints\" x values are not in increasing order"}},
        {"tf_number_overflow.json", {"tf_number_overflow.json: not valid JSON", "number overflow"}},
        {"no_such_map.json", {"no_such_map.json: no such preset"}},
        {"a_directory", {"a_directory: is a directory, expected a preset name or a ParaView colour-map JSON file"}},
    };
    for (const auto& f : tfs)
        cases.push_back({"--tf " + f.file, {"render", "good.nrrd", "-o", "OUT", "-q", "-P", "2", "--tf", f.file}, f.expect, {}});
    cases.push_back({"a FIFO as the transfer function", {"render", "good.nrrd", "--tf", "map.json", "-o", "OUT", "-q"},
                     {"map.json: is not a regular file"},
                     [](const fs::path& d) { BOOST_TEST_REQUIRE(mkfifo((d / "map.json").c_str(), 0644) == 0); }});

    // Options.
    auto good = [](std::vector<std::string> extra) {
        std::vector<std::string> a = {"render", "good.nrrd", "-o", "OUT", "-q"};
        a.insert(a.end(), extra.begin(), extra.end());
        return a;
    };
    cases.push_back({"an L that does not divide P", good({"-P", "4", "-L", "3"}), {"-L 3: the number of partitions must divide P = 4; valid values: 1, 2, 4"}, {}});
    cases.push_back({"an L that is not a number", good({"-L", "three"}), {"-L three: expected an integer dividing P, or auto"}, {}});
    cases.push_back({"a negative P", good({"-P", "-1"}), {"-P -1: the number of processors must be at least 1"}, {}});
    cases.push_back({"an empty image", good({"--image", "0x0"}), {"--image 0x0: expected WxH"}, {}});
    cases.push_back({"a zero step", good({"--step", "0"}), {"--step: the sample distance must be in (0, 64]"}, {}});
    cases.push_back({"a negative read-ahead", good({"--readahead", "-1"}), {"--readahead -1: must be 0 or more"}, {}});
    cases.push_back({"a negative read-ahead with -L auto",
                     good({"-L", "auto", "--readahead", "-1"}),
                     {"--readahead -1: must be 0 or more"},
                     {}});
    cases.push_back({"a negative P with -L auto",
                     good({"-L", "auto", "-P", "-2"}),
                     {"-P -2: the number of processors must be at least 1"},
                     {}});
    cases.push_back({"an unknown option", good({"--colour", "red"}), {"--colour", "see tvvr render --help"}, {}});
    cases.push_back({"no input", {"render", "-o", "OUT", "-q"}, {"INPUT is required"}, {}});
    cases.push_back({"a colour map nested 100 000 deep", {"render", "good.nrrd", "--tf", "deep.json", "-o", "OUT", "-q", "-P", "2"},
                     {"deep.json: JSON nested deeper than 64 levels"}, [](const fs::path& d) {
                         write_bytes(d / "deep.json", std::string(100000, '[') + std::string(100000, ']'));
                     }});
    // The camera path's keyframes list was copied after parsing, without the limit: SIGSEGV.
    cases.push_back({"a camera path nested 100 000 deep", {"render", "good.nrrd", "--camera-path", "deep_path.json", "-o", "OUT", "-q", "-P", "2"},
                     {"deep_path.json: JSON nested deeper than 64 levels"}, [](const fs::path& d) {
                         write_bytes(d / "deep_path.json",
                                     "{\"keyframes\": " + std::string(100000, '[') + std::string(100000, ']') + "}");
                     }});
    cases.push_back({"a bandwidth that would take for ever", good({"--io-bandwidth", "1e-300"}), {"--io-bandwidth: must be 0 (unlimited) or a finite rate of at least 0.001 MB/s"}, {}});
    cases.push_back({"an infinite --range", good({"--range=-inf,inf"}), {"--range: lo and hi must be finite"}, {}});
    cases.push_back({"a --range whose width overflows", good({"--range=-1e308,1e308"}), {"--range: lo and hi must be finite"}, {}});
    cases.push_back({"--dims with a zero", {"render", "raw_unnamed.raw", "--dims", "0x8x8", "--type", "u8", "-o", "OUT", "-q"},
                     {"--dims: expected N or XxYxZ with positive sizes, got '0x8x8'"}, {}});
    cases.push_back({"--dims whose product overflows", {"render", "raw_unnamed.raw", "--dims", "99999999999x99999999999x99999999999", "--type", "u8", "-o", "OUT", "-q"},
                     {"--dims: expected N or XxYxZ"}, {}});
    cases.push_back({"an unknown --type", {"render", "raw_unnamed.raw", "--dims", "8", "--type", "complex", "-o", "OUT", "-q"}, {"--type: unknown type 'complex'"}, {}});
    return cases;
}

}  // namespace

BOOST_AUTO_TEST_SUITE(bad_inputs)

BOOST_AUTO_TEST_CASE(bad_options_and_bad_control_files_give_one_line_each_naming_the_option_or_file) {
    for (const auto& c : option_cases()) check_case(c);
}

BOOST_AUTO_TEST_CASE(help_and_version_still_succeed_on_stdout) {
    case_dir dir;
    const outcome help = run_tvvr({"--help"}, dir.path);
    BOOST_TEST(help.exited);
    BOOST_TEST(help.status == 0);
    BOOST_TEST(help.err.empty());
    const outcome version = run_tvvr({"--version"}, dir.path);
    BOOST_TEST(version.status == 0);
    BOOST_TEST(version.err.empty());
}

BOOST_AUTO_TEST_SUITE_END()
