// Validation of the partitioning, with errors that list what would have been valid.
#include "runtime/partition.hpp"

#include <string>

#include "common/divisors.hpp"
#include "common/error.hpp"

namespace tvvr::runtime {

partition::partition(int processors, int groups) : p_(processors), l_(groups) {
    if (processors < 1)
        throw tvvr::error("-P " + std::to_string(processors) + ": the number of processors must be at least 1");
    if (groups < 1 || groups > processors || processors % groups != 0) {
        std::string valid;
        for (int l : divisors(processors)) valid += (valid.empty() ? "" : ", ") + std::to_string(l);
        throw tvvr::error("-L " + std::to_string(groups) + ": the number of partitions must divide P = " +
                          std::to_string(processors) + "; valid values: " + valid);
    }
}

}  // namespace tvvr::runtime
