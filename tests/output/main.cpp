// Boost.Test entry point of the output suite.
#define BOOST_TEST_MODULE output
#include <boost/test/unit_test.hpp>
