// The checks of a run's I/O settings.
#include "io/settings.hpp"

#include <cmath>
#include <string>

#include "common/error.hpp"

namespace tvvr::io {

void check(const settings& s) {
    if (s.readahead < 0) throw tvvr::error("--readahead " + std::to_string(s.readahead) + ": must be 0 or more");
    // Below 1 kB/s a step of a few MB takes hours: a typo, not an emulated disk.
    if (!(s.bandwidth_mbps == 0 || (s.bandwidth_mbps >= 0.001 && std::isfinite(s.bandwidth_mbps))))
        throw tvvr::error("--io-bandwidth: must be 0 (unlimited) or a finite rate of at least 0.001 MB/s");
}

}  // namespace tvvr::io
