// tvvr convert: store a series bricked for direct distribution.
#include <cstdio>
#include <memory>
#include <string>
#include <vector>

#include "app/cli.hpp"
#include "app/input_options.hpp"
#include "app/signals.hpp"
#include "common/error.hpp"
#include "pipeline/range.hpp"
#include "volume/codec.hpp"
#include "volume/series.hpp"

namespace tvvr::app {

void add_convert_command(CLI::App& app, context& ctx) {
    auto* sub = app.add_subcommand("convert", "store a series bricked for direct distribution");
    struct options : input_args {
        std::string out;
        int bricks = 0;
        std::string compress;
    };
    auto o = std::make_shared<options>();
    add_input_options(sub, *o, true, "value range lo,hi to record in the index");
    sub->add_option("-o,--output", o->out, "directory of the bricked store")->required();
    sub->add_option("--bricks", o->bricks, "bricks per step: the nodes of one group")->required();
    CLI::Option* compress = sub->add_option("--compress", o->compress,
                    "encode each brick: zfp:rate=R (bits per value, fixed size), zfp:accuracy=E (max abs error), or lossless "
                    "(blosc); decoded on the nodes that render them");
    sub->callback([o, compress, &ctx] {
        if (o->range == "per-step") throw tvvr::usage_error("--range per-step: only tvvr render normalises each step by its own range");
        // Given empty, it is a value like any other: parse_codec refuses it.
        const brick_codec codec = compress->count() == 0 ? brick_codec{uncompressed{}} : parse_codec(o->compress);
        const raw_options raw = parse_input_options(*o);
        const series s = open_series(o->inputs, raw);
        if (raw.range) pipeline::check_range(*raw.range, "--range");
        const auto r = pipeline::resolve_range(s, {.option = raw.range});
        // A signal stops between steps or writes: the temporary store goes, an old store stays.
        const stop_at_safe_points stop_cleanly;
        check_codec_fits(codec, s.type);
        const auto l = convert_to_bricked(s, o->out, o->bricks, r.range, codec, r.source == pipeline::range_source::option);
        if (l.compressed()) {
            std::uint64_t stored = 0;
            for (int st = 0; st < s.size(); ++st) stored += l.step_bytes(st);
            const double raw_bytes = static_cast<double>(l.step_file_bytes) * s.size();
            std::printf("wrote %d steps as %d bricks each to %s, %s: %llu bytes, %.3g x the uncompressed store (%s; range %g .. %g from %s, "
                        "decoded values %g .. %g)\n",
                        s.size(), l.decomp.size(), o->out.c_str(), codec_text(codec).c_str(), static_cast<unsigned long long>(stored),
                        static_cast<double>(stored) / raw_bytes, codec_error_bound(codec).c_str(), r.range.lo, r.range.hi,
                        pipeline::range_source_name(r.source), l.decoded_range->lo, l.decoded_range->hi);
        } else {
            std::printf("wrote %d steps as %d bricks each to %s (%llu bytes per step file, range %g .. %g from %s)\n",
                        s.size(), l.decomp.size(), o->out.c_str(), static_cast<unsigned long long>(l.step_file_bytes),
                        r.range.lo, r.range.hi, pipeline::range_source_name(r.source));
        }
        ctx.status = 0;
    });
}

}  // namespace tvvr::app
