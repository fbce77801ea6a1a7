// Boost.Test entry point of the runtime suite.
#define BOOST_TEST_MODULE runtime
#include <boost/test/unit_test.hpp>
