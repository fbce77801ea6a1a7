// tvvr synth: write a deterministic analytic time-varying series as NRRD.
#include <cstdio>
#include <filesystem>
#include <string>
#include <system_error>

#include "app/cli.hpp"
#include "app/signals.hpp"
#include "common/error.hpp"
#include "pipeline/manifest.hpp"
#include "volume/raw.hpp"
#include "volume/synth.hpp"

namespace tvvr::app {

void add_synth_command(CLI::App& app, context& ctx) {
    auto* sub = app.add_subcommand("synth", "write a deterministic analytic time-varying series as NRRD");
    struct options {
        std::string out, size = "128", type = "f32";
        int steps = 8;
    };
    auto o = std::make_shared<options>();
    sub->add_option("-o,--output", o->out, "directory to write synth_NNN.nrrd into")->required();
    sub->add_option("--steps", o->steps, "number of time steps")->capture_default_str();
    sub->add_option("--size", o->size, "N (a cube) or XxYxZ")->capture_default_str();
    sub->add_option("--type", o->type, "u8, u16 or f32")->capture_default_str();
    sub->callback([o, &ctx] {
        const dims3 d = parse_dims(o->size, "--size");
        const auto t = parse_scalar_type(o->type);
        if (!t || (*t != scalar_type::u8 && *t != scalar_type::u16 && *t != scalar_type::f32))
            throw error("--type: expected u8, u16 or f32, got '" + o->type + "'");
        // A signal stops between z-slices or writes: the step being written goes, the steps
        // before it stay (each is whole).
        const stop_at_safe_points stop_cleanly;
        // The directory is this synth's alone while it writes, as a render's is (a render or a
        // second synth into it at the same time is refused naming the holder's pid).
        std::error_code ec;
        std::filesystem::create_directories(o->out, ec);
        if (ec) throw error(o->out + ": cannot create (" + ec.message() + ")");
        const pipeline::output_dir_lock lock(o->out);
        const double gen = write_synth_series(o->out, d, *t, o->steps);
        std::printf("wrote %d steps of %lldx%lldx%lld %s to %s (%.3f s per step to generate)\n", o->steps,
                    static_cast<long long>(d.x), static_cast<long long>(d.y), static_cast<long long>(d.z),
                    std::string(scalar_name(*t)).c_str(), o->out.c_str(), gen / o->steps);
        ctx.status = 0;
    });
}

}  // namespace tvvr::app
