// tvvr's entry point: wires the command line to the modules; errors end here as one line.
#include "app/cli.hpp"

int main(int argc, char** argv) { return tvvr::app::run(argc, argv); }
