// Affinity through pthread_setaffinity_np / sched_getaffinity: real kernel state, no bookkeeping.
#include "runtime/pinning.hpp"

#include <pthread.h>
#include <sched.h>

namespace tvvr::runtime {

namespace {
std::vector<int> cores_of(const cpu_set_t& set) {
    std::vector<int> out;
    for (int c = 0; c < CPU_SETSIZE; ++c)
        if (CPU_ISSET(c, &set)) out.push_back(c);
    return out;
}
}  // namespace

std::vector<int> usable_cores() {
    cpu_set_t set;
    CPU_ZERO(&set);
    if (sched_getaffinity(0, sizeof set, &set) != 0) return {};
    return cores_of(set);
}

bool pin_this_thread(int core) {
    cpu_set_t set;
    CPU_ZERO(&set);
    CPU_SET(core, &set);
    return pthread_setaffinity_np(pthread_self(), sizeof set, &set) == 0;
}

std::vector<int> this_thread_affinity() {
    cpu_set_t set;
    CPU_ZERO(&set);
    if (pthread_getaffinity_np(pthread_self(), sizeof set, &set) != 0) return {};
    return cores_of(set);
}

}  // namespace tvvr::runtime
