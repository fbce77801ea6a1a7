// Boost.Test entry point of the live view's suite.
#define BOOST_TEST_MODULE serve
#include <boost/test/unit_test.hpp>
