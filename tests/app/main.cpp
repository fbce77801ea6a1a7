// Boost.Test entry point of the app suite: the tvvr binary as a user runs it.
#define BOOST_TEST_MODULE app
#include <boost/test/unit_test.hpp>
// Runs of tvvr (and -L auto in this process) use a temporary cache, never ~/.cache/tvvr/.
#include "support/cache_home.hpp"
