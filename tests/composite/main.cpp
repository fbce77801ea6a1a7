// Boost.Test entry point of the composite suite.
#define BOOST_TEST_MODULE composite
#include <boost/test/unit_test.hpp>
