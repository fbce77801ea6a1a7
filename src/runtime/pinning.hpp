// Pinning threads to cores, and reading back the affinity the kernel actually gave.
#pragma once

#include <vector>

namespace tvvr::runtime {

enum class pin_mode { automatic, on, off };

// Cores this process may run on (sched_getaffinity of the process), ascending.
std::vector<int> usable_cores();

// Pins the calling thread to `core`. Returns false when the kernel refuses.
bool pin_this_thread(int core);

// The cores the calling thread may run on now, as the kernel reports them.
std::vector<int> this_thread_affinity();

}  // namespace tvvr::runtime
