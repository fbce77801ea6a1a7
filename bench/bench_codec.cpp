// tvvr-bench codecs: the lossless candidates for a compressed bricked store (blosc with shuffle,
// zstd alone) and zfp's modes, on the analytic fixtures: ratio, encode and decode MB/s.
#include <blosc.h>
#include <zstd.h>

#include <chrono>
#include <cstdio>
#include <cstring>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include <CLI/CLI.hpp>

#include "bench_common.hpp"
#include "common/error.hpp"
#include "volume/codec.hpp"
#include "volume/decompose.hpp"
#include "volume/bricked.hpp"
#include "volume/synth.hpp"

namespace tvvr::bench {
namespace {

using clock = std::chrono::steady_clock;

// One candidate: encode a brick's voxels, decode them back into `out`.
struct candidate {
    std::string name;
    std::function<std::vector<std::byte>(std::span<const std::byte>, scalar_type, const box3&)> encode;
    std::function<void(std::span<const std::byte>, scalar_type, const box3&, std::span<std::byte>)> decode;
    bool exact = true;
};

candidate blosc_candidate(const char* compressor, int level) {
    candidate c;
    c.name = std::string("blosc-") + compressor + "-shuffle-" + std::to_string(level);
    c.encode = [compressor, level](std::span<const std::byte> v, scalar_type t, const box3&) {
        std::vector<std::byte> out(v.size() + BLOSC_MAX_OVERHEAD);
        const int n = blosc_compress_ctx(level, BLOSC_SHUFFLE, scalar_size(t), v.size(), v.data(), out.data(), out.size(),
                                         compressor, 0, 1);
        if (n <= 0) throw error("blosc failed");
        out.resize(static_cast<std::size_t>(n));
        return out;
    };
    c.decode = [](std::span<const std::byte> s, scalar_type, const box3&, std::span<std::byte> out) {
        if (blosc_decompress_ctx(s.data(), out.data(), out.size(), 1) < 0) throw error("blosc failed");
    };
    return c;
}

candidate zstd_candidate(int level) {
    candidate c;
    c.name = "zstd-" + std::to_string(level);
    c.encode = [level](std::span<const std::byte> v, scalar_type, const box3&) {
        std::vector<std::byte> out(ZSTD_compressBound(v.size()));
        const std::size_t n = ZSTD_compress(out.data(), out.size(), v.data(), v.size(), level);
        if (ZSTD_isError(n)) throw error(std::string("zstd: ") + ZSTD_getErrorName(n));
        out.resize(n);
        return out;
    };
    c.decode = [](std::span<const std::byte> s, scalar_type, const box3&, std::span<std::byte> out) {
        const std::size_t n = ZSTD_decompress(out.data(), out.size(), s.data(), s.size());
        if (ZSTD_isError(n) || n != out.size()) throw error("zstd failed");
    };
    return c;
}

candidate codec_candidate(const brick_codec& k) {
    candidate c;
    c.name = codec_text(k);
    c.exact = !std::holds_alternative<zfp_rate>(k) && !std::holds_alternative<zfp_accuracy>(k);
    c.encode = [k](std::span<const std::byte> v, scalar_type t, const box3& b) { return encode_brick(k, v, t, b); };
    c.decode = [k](std::span<const std::byte> s, scalar_type t, const box3& b, std::span<std::byte> out) {
        decode_brick(k, s, t, b, out);
    };
    return c;
}

}  // namespace

void add_codec_bench(CLI::App& app, int& status) {
    struct options {
        std::string csv = "codecs.csv";
        int size = 128;
        int steps = 4;
        int bricks = 2;
        int repeat = 5;
    };
    auto opt = std::make_shared<options>();
    auto* sub = app.add_subcommand("codecs", "compressed bricks: blosc with shuffle against zstd (lossless), and zfp; ratio, "
                                             "encode and decode MB/s on the synth fixtures");
    sub->add_option("--csv", opt->csv, "CSV file to append rows to")->capture_default_str();
    sub->add_option("--size", opt->size, "edge of the synth volume")->capture_default_str();
    sub->add_option("--steps", opt->steps, "synth steps (the series' first, middle and last look different)")->capture_default_str();
    sub->add_option("--bricks", opt->bricks, "bricks per step, as tvvr convert cuts them")->capture_default_str();
    sub->add_option("--repeat", opt->repeat, "decodes of each brick; the median is reported")->capture_default_str();
    sub->callback([opt, &status] {
        csv_writer out(opt->csv, "benchmark,codec,type,size,steps,bricks,ratio,encode_mbps,decode_mbps_median,decode_mbps_min,"
                                 "decode_mbps_max,exact,unit");
        std::vector<candidate> cands = {blosc_candidate("lz4", 9), blosc_candidate("lz4", 5), blosc_candidate("zstd", 5),
                                        blosc_candidate("zstd", 1), zstd_candidate(1), zstd_candidate(3), zstd_candidate(9),
                                        codec_candidate(lossless{}), codec_candidate(zfp_rate{8}),
                                        codec_candidate(zfp_accuracy{1e-3})};
        const dims3 dims{opt->size, opt->size, opt->size};
        for (scalar_type t : {scalar_type::f32, scalar_type::u16, scalar_type::u8}) {
            std::vector<std::vector<std::byte>> steps;
            for (int s = 0; s < opt->steps; ++s) steps.push_back(synth_step(dims, t, s, opt->steps));
            const bricked_layout l = make_bricked_layout(dims, t, opt->bricks);
            for (const candidate& c : cands) {
                if (!c.exact && t != scalar_type::f32) continue;  // zfp: float and double only
                double raw = 0, stored = 0, enc_s = 0;
                std::vector<double> rates;
                std::vector<std::pair<std::vector<std::byte>, box3>> encoded;
                for (const auto& vox : steps)
                    for (const auto& e : l.bricks) {
                        const auto brick = extract_box(vox, dims, t, e.box);
                        const auto t0 = clock::now();
                        auto enc = c.encode(brick, t, e.box);
                        enc_s += std::chrono::duration<double>(clock::now() - t0).count();
                        raw += static_cast<double>(brick.size());
                        stored += static_cast<double>(enc.size());
                        if (c.exact) {  // the round trip itself, once
                            std::vector<std::byte> back(brick.size());
                            c.decode(enc, t, e.box, back);
                            if (back != brick) throw error(c.name + ": the round trip is not exact");
                        }
                        encoded.emplace_back(std::move(enc), e.box);
                    }
                std::vector<std::byte> room;
                for (int r = 0; r < opt->repeat; ++r) {
                    const auto t0 = clock::now();
                    for (const auto& [enc, box] : encoded) {
                        room.resize(static_cast<std::size_t>(box.count()) * scalar_size(t));
                        c.decode(enc, t, box, room);
                    }
                    rates.push_back(raw / 1e6 / std::chrono::duration<double>(clock::now() - t0).count());
                }
                const stats s = summarize(rates);
                char line[512];
                std::snprintf(line, sizeof line, "codecs,%s,%s,%d,%d,%d,%.4f,%.1f,%.1f,%.1f,%.1f,%d,MB/s of voxels", c.name.c_str(),
                              std::string(scalar_name(t)).c_str(), opt->size, opt->steps, opt->bricks, stored / raw, raw / 1e6 / enc_s,
                              s.median, s.min, s.max, c.exact ? 1 : 0);
                out.row(line);
                std::printf("%-24s %-7s ratio %.4f  encode %7.1f MB/s  decode %7.1f MB/s (min %.1f, max %.1f)\n", c.name.c_str(),
                            std::string(scalar_name(t)).c_str(), stored / raw, raw / 1e6 / enc_s, s.median, s.min, s.max);
            }
        }
        status = 0;
    });
}

}  // namespace tvvr::bench
