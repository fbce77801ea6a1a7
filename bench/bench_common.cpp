// Machine description, statistics and CSV output shared by every benchmark.
#include "bench_common.hpp"

#include <sys/utsname.h>
#include <unistd.h>

#include <algorithm>
#include <fstream>

#include "common/error.hpp"

namespace tvvr::bench {

machine_info this_machine() {
    machine_info m;
    m.cores = static_cast<int>(sysconf(_SC_NPROCESSORS_ONLN));
    std::ifstream cpuinfo("/proc/cpuinfo");
    for (std::string line; std::getline(cpuinfo, line);) {
        if (line.rfind("model name", 0) == 0) {
            auto p = line.find(':');
            if (p != std::string::npos) m.cpu = line.substr(p + 2);
            break;
        }
    }
    std::replace(m.cpu.begin(), m.cpu.end(), ',', ' ');
    utsname u{};
    if (uname(&u) == 0) m.kernel = u.release;
    return m;
}

stats summarize(std::vector<double> xs) {
    stats s;
    s.n = static_cast<int>(xs.size());
    if (xs.empty()) return s;
    std::sort(xs.begin(), xs.end());
    const std::size_t n = xs.size();
    s.median = n % 2 ? xs[n / 2] : 0.5 * (xs[n / 2 - 1] + xs[n / 2]);
    s.min = xs.front();
    s.max = xs.back();
    return s;
}

csv_writer::csv_writer(const std::string& path, const std::string& header) {
    std::FILE* probe = std::fopen(path.c_str(), "r");
    bool fresh = true;
    if (probe) {
        fresh = std::fgetc(probe) == EOF;
        std::fclose(probe);
    }
    f_ = std::fopen(path.c_str(), "a");
    if (!f_) throw tvvr::error(path + ": cannot open for writing");
    const machine_info m = this_machine();
    machine_prefix_ = std::to_string(m.cores) + "," + m.cpu + "," + m.kernel + ",";
    if (fresh) std::fprintf(f_, "cores,cpu,kernel,%s\n", header.c_str());
}

csv_writer::~csv_writer() {
    if (f_) std::fclose(f_);
}

void csv_writer::row(const std::string& fields) {
    std::fprintf(f_, "%s%s\n", machine_prefix_.c_str(), fields.c_str());
    std::fflush(f_);
}

}  // namespace tvvr::bench
