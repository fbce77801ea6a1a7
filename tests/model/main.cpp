// Boost.Test entry point of the model suite.
#define BOOST_TEST_MODULE model
#include <boost/test/unit_test.hpp>
