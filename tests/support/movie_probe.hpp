// Decodes a movie with libavformat/libavcodec for tests: its codec, pixel format, size, frame
// rate and every decoded picture's luma plane.
#pragma once

extern "C" {
#include <libavcodec/avcodec.h>
#include <libavformat/avformat.h>
}

#include <filesystem>
#include <stdexcept>
#include <string>
#include <vector>

namespace tvvr::test {

struct movie_probe {
    AVCodecID codec = AV_CODEC_ID_NONE;
    int pix_fmt = -1;
    int width = 0, height = 0;
    AVRational rate{0, 1};
    std::vector<std::vector<unsigned char>> luma;  // one plane per decoded picture, width x height
    int frames() const { return static_cast<int>(luma.size()); }
};

inline movie_probe probe_movie(const std::filesystem::path& path) {
    movie_probe p;
    AVFormatContext* fmt = nullptr;
    if (avformat_open_input(&fmt, path.c_str(), nullptr, nullptr) != 0) throw std::runtime_error(path.string() + ": cannot open");
    if (avformat_find_stream_info(fmt, nullptr) < 0) throw std::runtime_error(path.string() + ": no stream info");
    const int si = av_find_best_stream(fmt, AVMEDIA_TYPE_VIDEO, -1, -1, nullptr, 0);
    if (si < 0) throw std::runtime_error(path.string() + ": no video stream");
    const AVStream* st = fmt->streams[si];
    p.codec = st->codecpar->codec_id;
    p.pix_fmt = st->codecpar->format;
    p.width = st->codecpar->width;
    p.height = st->codecpar->height;
    p.rate = st->avg_frame_rate;
    const AVCodec* dec = avcodec_find_decoder(p.codec);
    AVCodecContext* ctx = avcodec_alloc_context3(dec);
    avcodec_parameters_to_context(ctx, st->codecpar);
    if (avcodec_open2(ctx, dec, nullptr) != 0) throw std::runtime_error(path.string() + ": no decoder");
    AVPacket* pkt = av_packet_alloc();
    AVFrame* f = av_frame_alloc();
    auto drain = [&] {
        while (avcodec_receive_frame(ctx, f) == 0) {
            std::vector<unsigned char> y(static_cast<std::size_t>(f->width) * static_cast<std::size_t>(f->height));
            for (int r = 0; r < f->height; ++r)
                for (int c = 0; c < f->width; ++c)
                    y[static_cast<std::size_t>(r) * static_cast<std::size_t>(f->width) + static_cast<std::size_t>(c)] = f->data[0][r * f->linesize[0] + c];
            p.luma.push_back(std::move(y));
        }
    };
    while (av_read_frame(fmt, pkt) >= 0) {
        if (pkt->stream_index == si) {
            avcodec_send_packet(ctx, pkt);
            drain();
        }
        av_packet_unref(pkt);
    }
    avcodec_send_packet(ctx, nullptr);
    drain();
    av_frame_free(&f);
    av_packet_free(&pkt);
    avcodec_free_context(&ctx);
    avformat_close_input(&fmt);
    return p;
}

}  // namespace tvvr::test
