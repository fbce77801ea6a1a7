// Boost.Test entry point of the pipeline suite.
#define BOOST_TEST_MODULE pipeline
#include <boost/test/unit_test.hpp>
// Runs of tvvr (and -L auto in this process) use a temporary cache, never ~/.cache/tvvr/.
#include "support/cache_home.hpp"
