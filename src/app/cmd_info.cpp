// tvvr info: what a series holds: steps, sizes, type, spacing, bytes, range, bricked layout.
#include <algorithm>
#include <cstdio>
#include <memory>
#include <string>
#include <vector>

#include "app/cli.hpp"
#include "app/input_options.hpp"
#include "common/error.hpp"
#include "pipeline/range.hpp"
#include "volume/series.hpp"

namespace tvvr::app {
namespace {

std::string range_text(const pipeline::resolved_range& r) {
    char b[96];
    std::snprintf(b, sizeof b, "%g .. %g (from %s)", r.range.lo, r.range.hi, pipeline::range_source_name(r.source));
    return b;
}

}  // namespace

void add_info_command(CLI::App& app, context& ctx) {
    auto* sub = app.add_subcommand("info", "describe a series: format, variable, steps, sizes, type, spacing, origin, times, bytes, range");
    using options = input_args;
    auto o = std::make_shared<options>();
    add_input_options(sub, *o, true, "value range lo,hi (instead of headers or a scan)");
    sub->callback([o, &ctx] {
        if (o->range == "per-step") throw tvvr::usage_error("--range per-step: only tvvr render normalises each step by its own range");
        raw_options raw = parse_input_options(*o);
        // Several variables and no --var: info describes the first and lists them all (render
        // asks which one).
        raw.first_of_several = true;
        const series s = open_input(*o, raw);
        if (raw.range) pipeline::check_range(*raw.range, "--range");
        const auto r = pipeline::resolve_range(s, {.option = raw.range});
        std::printf("format:   %s\n", s.format.c_str());
        if (!s.variable.empty())
            std::printf("variable: %s%s\n", s.variable.c_str(),
                        raw.variable.empty() && s.arrays.size() > 1 ? " (the first of those listed below; --var chooses)" : "");
        std::printf("steps:    %d\n", s.size());
        std::printf("first:    %s\nlast:     %s\n", s.steps.front().source.string().c_str(),
                    s.steps.back().source.string().c_str());
        std::printf("sizes:    %lld x %lld x %lld\n", static_cast<long long>(s.dims.x),
                    static_cast<long long>(s.dims.y), static_cast<long long>(s.dims.z));
        std::printf("type:     %s\n", std::string(scalar_name(s.type)).c_str());
        std::printf("spacing:  %g %g %g\n", s.spacing[0], s.spacing[1], s.spacing[2]);
        std::printf("origin:   %g %g %g\n", s.origin[0], s.origin[1], s.origin[2]);
        if (!s.geometry_override.empty()) std::printf("geometry: %s for every step (--spacing, --origin)\n", s.geometry_override.c_str());
        // Steps drawn on another grid than the first's, each where its world box is.
        for (int i = 1, listed = 0; i < s.size(); ++i) {
            const grid_geometry g = s.geometry_of(i), p = s.geometry_of(i - 1);
            if (g == p) continue;
            if (listed++ == 8) {
                std::printf("  ... and more steps whose geometry changes\n");
                break;
            }
            std::printf("  step %d: spacing %g %g %g, origin %g %g %g\n", i, g.spacing[0], g.spacing[1], g.spacing[2],
                        g.origin[0], g.origin[1], g.origin[2]);
        }
        if (s.time_of(0) && s.time_of(s.size() - 1)) {
            const std::string units = s.time_units.empty() ? "" : " (" + s.time_units + ")";
            std::printf("time:     %.9g .. %.9g%s\n", *s.time_of(0), *s.time_of(s.size() - 1), units.c_str());
        } else {
            std::printf("time:     not in the files (frames are numbered by step)\n");
        }
        const auto& f = s.steps.front();
        std::printf("encoding: %s%s\n", encoding_name(f).c_str(),
                    scalar_size(f.stored) > 1 ? (f.big_endian ? ", big endian" : ", little endian") : "");
        std::uint64_t disk = 0;
        for (const auto& st : s.steps) disk += st.length;
        const double mib = 1024.0 * 1024.0;
        std::printf("bytes:    %llu per step (%.1f MiB), %llu in all (%.1f MiB); on disk %llu\n",
                    static_cast<unsigned long long>(s.voxel_bytes()), static_cast<double>(s.voxel_bytes()) / mib,
                    static_cast<unsigned long long>(s.voxel_bytes() * static_cast<std::uint64_t>(s.size())),
                    static_cast<double>(s.voxel_bytes()) * s.size() / mib, static_cast<unsigned long long>(disk));
        std::string how = pipeline::range_source_name(r.source);
        if (r.source == pipeline::range_source::scan) how += " of all " + std::to_string(r.scanned.size()) + " steps";
        std::printf("range:    %g .. %g (from %s)\n", r.range.lo, r.range.hi, how.c_str());
        // Every array or variable a volume can be made of, each with its range (the headers', else
        // a scan of every step, as for the one read).
        if (s.arrays.empty()) {
            std::printf("arrays:   one unnamed volume (%s holds no named arrays)\n", s.format.c_str());
        } else {
            std::printf("arrays:   %zu\n", s.arrays.size());
            for (const auto& a : s.arrays) {
                std::string range;
                if (!a.readable) {
                    range = "not read (type " + a.type + ")";
                } else if (a.name == s.variable || s.arrays.size() == 1) {
                    range = range_text(r);
                } else {
                    try {
                        raw_options other = raw;
                        other.variable = a.components > 1 ? a.name + ":magnitude" : a.name;
                        other.range.reset();
                        const series o2 = open_series(o->inputs, other);
                        range = range_text(pipeline::resolve_range(o2, {}));
                    } catch (const tvvr::error& e) {
                        range = std::string("not read: ") + e.what();
                    }
                }
                std::printf("  %s%s: %s, %d component%s%s, range %s%s\n", a.name.c_str(), a.name == s.variable ? " (read)" : "",
                            a.type.c_str(), a.components, a.components == 1 ? "" : "s",
                            a.units.empty() ? "" : (", units " + a.units).c_str(), range.c_str(),
                            a.shape.empty() ? "" : (", " + a.shape).c_str());
            }
        }
        if (s.bricked) {
            const bricked_layout& l = *s.bricked;
            if (l.compressed()) {
                // The ratio against the uncompressed store of the same bricks (ghost layers and
                // alignment included), over every step.
                std::uint64_t stored = 0;
                for (int st = 0; st < s.size(); ++st) stored += l.step_bytes(st);
                const double raw_bytes = static_cast<double>(l.step_file_bytes) * s.size();
                std::printf("bricked:  %d bricks (ghost layer included), compressed\n", l.decomp.size());
                std::printf("codec:    %s, %llu bytes stored, %.4g x the uncompressed store (%.0f bytes; %.3g : 1)\n",
                            codec_text(l.codec).c_str(), static_cast<unsigned long long>(stored), static_cast<double>(stored) / raw_bytes,
                            raw_bytes, raw_bytes / static_cast<double>(stored));
                std::printf("error:    %s\n", codec_error_bound(l.codec).c_str());
                // The input's and the decoded voxels' min/max over every step (convert decodes
                // each brick after encoding it); an index written before they were kept has none.
                if (l.decoded_range) {
                    value_range in = l.ranges.front().input;
                    for (const auto& r : l.ranges) in = {std::min(in.lo, r.input.lo), std::max(in.hi, r.input.hi)};
                    std::printf("decoded:  values %g .. %g (the input's %g .. %g)\n", l.decoded_range->lo, l.decoded_range->hi, in.lo, in.hi);
                } else {
                    std::printf("decoded:  values not recorded (an index from before they were)\n");
                }
            } else {
                std::printf("bricked:  %d bricks (ghost layer included), %llu bytes per step file\n",
                            l.decomp.size(), static_cast<unsigned long long>(l.step_file_bytes));
                std::printf("codec:    none (the voxels as they are)\n");
            }
            for (int b = 0; b < l.decomp.size(); ++b) {
                const auto& e = l.bricks[static_cast<std::size_t>(b)];
                const stored_brick w = l.where(0, b);
                std::printf("  brick %d: [%lld,%lld,%lld]-[%lld,%lld,%lld) offset %llu length %llu%s\n", b,
                            static_cast<long long>(e.box.lo[0]), static_cast<long long>(e.box.lo[1]),
                            static_cast<long long>(e.box.lo[2]), static_cast<long long>(e.box.hi[0]),
                            static_cast<long long>(e.box.hi[1]), static_cast<long long>(e.box.hi[2]),
                            static_cast<unsigned long long>(w.offset), static_cast<unsigned long long>(w.length),
                            l.compressed() ? (" (step 0; " + std::to_string(e.length) + " bytes decoded)").c_str() : "");
            }
        }
        ctx.status = 0;
    });
}

}  // namespace tvvr::app
