// tvvr's entry point: wires the command line to the modules; errors end here as one line.
#include "app/cli.hpp"
#include "common/huge_pages.hpp"
#include "common/out_of_memory.hpp"

// Before every static initialiser of the program (prioritised constructors run first): a
// bad_alloc in one (CLI11's global validators) is the one line too, not std::terminate's abort.
[[gnu::constructor(101)]] static void prepare_early() {
    tvvr::prepare_for_out_of_memory("tvvr");
    tvvr::keep_freed_memory();  // common/huge_pages.hpp
}

int main(int argc, char** argv) { return tvvr::app::run(argc, argv); }
