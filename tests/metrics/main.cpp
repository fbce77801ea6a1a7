// Boost.Test entry point of the metrics suite.
#define BOOST_TEST_MODULE metrics
#include <boost/test/unit_test.hpp>
