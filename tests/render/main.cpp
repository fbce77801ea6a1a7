// Boost.Test entry point of the render suite.
#define BOOST_TEST_MODULE render
#include <boost/test/unit_test.hpp>
