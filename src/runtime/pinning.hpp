// Pinning threads to cores, and reading back the affinity the kernel actually gave.
#pragma once

#include <vector>

#include "common/names.hpp"

namespace tvvr::runtime {

enum class pin_mode { automatic, on, off };
inline constexpr enum_name<pin_mode> pin_mode_names[] = {
    {pin_mode::automatic, "auto"}, {pin_mode::on, "on"}, {pin_mode::off, "off"}};

// Cores this process may run on (sched_getaffinity of the process), ascending.
std::vector<int> usable_cores();

// Pins the calling thread to `core`. Returns false when the kernel refuses.
bool pin_this_thread(int core);

// The cores the calling thread may run on now, as the kernel reports them.
std::vector<int> this_thread_affinity();

}  // namespace tvvr::runtime
