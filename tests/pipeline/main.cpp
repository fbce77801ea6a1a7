// Boost.Test entry point of the pipeline suite.
#define BOOST_TEST_MODULE pipeline
#include <boost/test/unit_test.hpp>
