// What every benchmark row carries: the machine, the statistics of repeats, one CSV writer.
#pragma once

#include <chrono>
#include <cstdio>
#include <string>
#include <vector>

#include <CLI/CLI.hpp>

namespace tvvr::bench {

// The machine a row was measured on: cores online, CPU model, kernel.
struct machine_info {
    int cores = 0;
    std::string cpu;
    std::string kernel;
};
machine_info this_machine();

// Median and spread (max - min) of repeated measurements; the spread is the honest noise figure.
struct stats {
    double median = 0, min = 0, max = 0;
    int n = 0;
    double spread() const { return max - min; }
};
stats summarize(std::vector<double> xs);

// Appends rows to a CSV file; writes the header when the file is new or empty.
// Every row starts with the machine columns: cores,cpu,kernel.
class csv_writer {
public:
    csv_writer(const std::string& path, const std::string& header);  // header without machine columns
    ~csv_writer();
    csv_writer(const csv_writer&) = delete;
    csv_writer& operator=(const csv_writer&) = delete;
    void row(const std::string& fields);  // comma-separated, already formatted
private:
    std::FILE* f_ = nullptr;
    std::string machine_prefix_;
};

inline double now_s() {
    return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count();
}

// Subcommands, one per file.
void add_runtime_bench(CLI::App& app, int& status);
void add_io_bench(CLI::App& app, int& status);
void add_render_bench(CLI::App& app, int& status);
void add_soak_bench(CLI::App& app, int& status);

}  // namespace tvvr::bench
