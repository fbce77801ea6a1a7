// Boost.Test entry point of the live view's suite.
#define BOOST_TEST_MODULE serve
#include <boost/test/unit_test.hpp>
// test_cli.cpp runs tvvr: its runs use a temporary cache, never ~/.cache/tvvr/.
#include "support/cache_home.hpp"
