// Boost.Test entry point of the harness suite.
#define BOOST_TEST_MODULE bench
#include <boost/test/unit_test.hpp>
