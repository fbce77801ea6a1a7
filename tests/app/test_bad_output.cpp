// An output directory that cannot be made, through the real tvvr binary: one line naming it,
// exit 1, nothing rendered, the file in the way untouched.
#include <boost/test/unit_test.hpp>

#include <string>
#include <vector>

#include "bad_inputs.hpp"

using namespace tvvr::test::bad_inputs;

BOOST_AUTO_TEST_SUITE(bad_inputs)

BOOST_AUTO_TEST_CASE(an_unwritable_output_folder_is_named_and_nothing_is_rendered) {
    struct out_case {
        std::string name, out, expect;
    };
    // Tests run as root, so a read-only mode would not stop a write: /proc refuses new entries to
    // anyone, and a file in the way cannot become a folder.
    const std::vector<out_case> cases = {
        {"under /proc", "/proc/tvvr-frames", "/proc/tvvr-frames: cannot create the output directory"},
        {"a file in the way", "good.nrrd", "good.nrrd: cannot create the output directory"},
        {"a file in the path", "good.nrrd/frames", "good.nrrd/frames: cannot create the output directory"},
    };
    for (const auto& c : cases) {
        BOOST_TEST_CONTEXT("output " << c.name) {
            case_dir dir;
            const outcome o = run_tvvr({"render", "good.nrrd", "-o", c.out, "-q", "-P", "2"}, dir.path);
            BOOST_TEST(o.exited);
            BOOST_TEST(o.status == 1);
            BOOST_TEST(count_lines(o.err) == 1u, o.err);
            BOOST_TEST(o.err.find(c.expect) != std::string::npos, o.err);
            BOOST_TEST(fs::is_regular_file(dir.path / "good.nrrd"));  // the file in the way is untouched
            BOOST_TEST(fs::file_size(dir.path / "good.nrrd") == 62u + 512u);
        }
    }
}

BOOST_AUTO_TEST_SUITE_END()
