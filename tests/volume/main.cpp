// Boost.Test entry point of the volume suite.
#define BOOST_TEST_MODULE volume
#include <boost/test/unit_test.hpp>
