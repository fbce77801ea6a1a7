// tvvr convert: store a series bricked for direct distribution.
#include <cstdio>
#include <memory>
#include <string>
#include <vector>

#include "app/cli.hpp"
#include "common/error.hpp"
#include "volume/series.hpp"

namespace tvvr::app {

void add_convert_command(CLI::App& app, context& ctx) {
    auto* sub = app.add_subcommand("convert", "store a series bricked for direct distribution");
    struct options {
        std::vector<std::string> inputs;
        std::string out, dims, type, range;
        bool big_endian = false;
        int bricks = 0;
    };
    auto o = std::make_shared<options>();
    sub->add_option("INPUT", o->inputs, "directory, glob pattern or files")->required();
    sub->add_option("-o,--output", o->out, "directory of the bricked store")->required();
    sub->add_option("--bricks", o->bricks, "bricks per step: the nodes of one group")->required();
    sub->add_option("--dims", o->dims, "sizes of raw files, XxYxZ");
    sub->add_option("--type", o->type, "type of raw files (uint8, int16, float, ...)");
    sub->add_flag("--big-endian", o->big_endian, "raw files are big endian");
    sub->add_option("--range", o->range, "value range lo,hi to record in the index");
    sub->callback([o, &ctx] {
        raw_options raw;
        if (!o->dims.empty()) raw.dims = parse_dims(o->dims, "--dims");
        if (!o->type.empty()) {
            raw.type = parse_scalar_type(o->type);
            if (!raw.type) throw error("--type: unknown type '" + o->type + "'");
        }
        raw.big_endian = o->big_endian;
        if (!o->range.empty()) raw.range = parse_range(o->range, "--range");
        const series s = open_series(o->inputs, raw);
        const auto r = resolve_range(s, raw.range);
        const auto l = convert_to_bricked(s, o->out, o->bricks, r.range);
        std::printf("wrote %d steps as %d bricks each to %s (%llu bytes per step file, range %g .. %g from %s)\n",
                    s.size(), l.decomp.size(), o->out.c_str(), static_cast<unsigned long long>(l.step_file_bytes),
                    r.range.lo, r.range.hi, range_source_name(r.source));
        ctx.status = 0;
    });
}

}  // namespace tvvr::app
