// libavformat/libavcodec: container and encoder set-up, RGB -> yuv420p with swscale, packets out.
#include "output/movie.hpp"

#include <cassert>

extern "C" {
#include <libavcodec/avcodec.h>
#include <libavformat/avformat.h>
#include <libavutil/imgutils.h>
#include <libavutil/opt.h>
#include <libswscale/swscale.h>
#include <libswscale/version.h>
}

#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <optional>
#include <string>

#include "common/error.hpp"
#include "common/shared_library.hpp"
#include "common/out_of_memory.hpp"
#include "common/write_file.hpp"

namespace tvvr::output {
namespace {

// FFmpeg's libraries are loaded when the first movie is opened, not linked: with their codecs'
// dependencies they are 134 of tvvr's 157 shared libraries, and mapping and relocating them cost
// every run about 40 ms of start-up (`tvvr --version` 0.07 s against 0.03 s now; a 16-step job
// takes 0.25 s) whether it writes a movie or not.
// The sonames come from the headers tvvr was built with. The functions movie.cpp calls, each with
// the library that defines it:
#define TVVR_FFMPEG_FUNCTIONS(X) \
    X(util, av_frame_alloc) \
    X(util, av_frame_free) \
    X(util, av_frame_get_buffer) \
    X(util, av_frame_make_writable) \
    X(format, av_interleaved_write_frame) \
    X(util, av_log_set_level) \
    X(util, av_opt_set) \
    X(codec, av_packet_alloc) \
    X(codec, av_packet_free) \
    X(codec, av_packet_rescale_ts) \
    X(util, av_strerror) \
    X(format, av_write_trailer) \
    X(codec, avcodec_alloc_context3) \
    X(codec, avcodec_find_encoder) \
    X(codec, avcodec_find_encoder_by_name) \
    X(codec, avcodec_free_context) \
    X(codec, avcodec_get_name) \
    X(codec, avcodec_open2) \
    X(codec, avcodec_parameters_from_context) \
    X(codec, avcodec_receive_packet) \
    X(codec, avcodec_send_frame) \
    X(format, avformat_alloc_output_context2) \
    X(format, avformat_free_context) \
    X(format, avformat_new_stream) \
    X(format, avformat_write_header) \
    X(format, avio_alloc_context) \
    X(format, avio_context_free) \
    X(format, avio_flush) \
    X(util, av_free) \
    X(util, av_malloc) \
    X(scale, sws_freeContext) \
    X(scale, sws_getContext) \
    X(scale, sws_scale)

struct ffmpeg {
#define TVVR_MEMBER(lib, name) decltype(&::name) name;
    TVVR_FFMPEG_FUNCTIONS(TVVR_MEMBER)
#undef TVVR_MEMBER
};

#define TVVR_SONAME(lib, major) "lib" lib ".so." AV_STRINGIFY(major)

const ffmpeg& av() {
    static const ffmpeg lib = [] {
        const std::string purpose = "cannot write a movie";
        const shared_library util(TVVR_SONAME("avutil", LIBAVUTIL_VERSION_MAJOR), purpose);
        const shared_library scale(TVVR_SONAME("swscale", LIBSWSCALE_VERSION_MAJOR), purpose);
        const shared_library codec(TVVR_SONAME("avcodec", LIBAVCODEC_VERSION_MAJOR), purpose);
        const shared_library format(TVVR_SONAME("avformat", LIBAVFORMAT_VERSION_MAJOR), purpose);
        ffmpeg f{};
#define TVVR_LOAD(lib, name) lib.load(#name, f.name);
        TVVR_FFMPEG_FUNCTIONS(TVVR_LOAD)
#undef TVVR_LOAD
        return f;
    }();
    return lib;
}

std::string av_text(int code) {
    char buf[AV_ERROR_MAX_STRING_SIZE] = {};
    av().av_strerror(code, buf, sizeof buf);
    return buf;
}

struct container_kind {
    const char* format;        // libavformat's muxer
    const char* encoder;       // the preferred encoder
    AVCodecID codec;           // any encoder of this codec otherwise
    int default_crf;
    int max_crf;               // the encoder's bound (the least is 0)
};
container_kind kind_of(const std::filesystem::path& path) {
    const auto ext = path.extension().string();
    if (ext == ".mp4") return {"mp4", "libx264", AV_CODEC_ID_H264, 23, 51};
    if (ext == ".webm") return {"webm", "libvpx-vp9", AV_CODEC_ID_VP9, 31, 63};
    throw error(path.string() + ": a movie must end in .mp4 (H.264) or .webm (VP9)");
}

// The movie's bytes go to the temporary's descriptor through these (a custom AVIOContext), not
// through libavformat's file protocol, which opens a name with O_CREAT | O_TRUNC and so would
// follow a link planted there. FFmpeg 7 made the buffer const.
#if LIBAVFORMAT_VERSION_MAJOR >= 61
using packet_bytes = const uint8_t*;
#else
using packet_bytes = uint8_t*;
#endif

int write_to_fd(void* opaque, packet_bytes buf, int size) {
    const int fd = *static_cast<const int*>(opaque);
    int done = 0;
    while (done < size) {
        const ssize_t n = ::write(fd, buf + done, static_cast<std::size_t>(size - done));
        if (n < 0 && errno == EINTR) continue;
        if (n <= 0) return AVERROR(n < 0 ? errno : ENOSPC);
        done += static_cast<int>(n);
    }
    return size;
}

int64_t seek_fd(void* opaque, int64_t offset, int whence) {
    const int fd = *static_cast<const int*>(opaque);
    if (whence & AVSEEK_SIZE) {
        struct stat st {};
        return ::fstat(fd, &st) == 0 ? static_cast<int64_t>(st.st_size) : AVERROR(errno);
    }
    const off_t at = ::lseek(fd, static_cast<off_t>(offset), whence & ~AVSEEK_FORCE);
    return at < 0 ? AVERROR(errno) : static_cast<int64_t>(at);
}

}  // namespace

void check_movie_path(const std::filesystem::path& path) { (void)kind_of(path); }

crf_bound crf_limit(const std::filesystem::path& path) {
    const container_kind k = kind_of(path);
    return {k.max_crf, k.codec == AV_CODEC_ID_H264 ? "H.264" : "VP9"};
}

struct movie_writer::impl {
    std::filesystem::path path;
    std::optional<temporary_file> file;  // where the movie is written until finalise renames it
    int fd = -1;                         // file's descriptor, for the AVIOContext's callbacks
    int width = 0, height = 0, enc_w = 0, enc_h = 0;
    AVFormatContext* fmt = nullptr;
    AVCodecContext* enc = nullptr;
    AVStream* stream = nullptr;
    SwsContext* sws = nullptr;
    AVFrame* frame = nullptr;
    AVPacket* packet = nullptr;
    std::vector<unsigned char> padded;  // the frame grown to even sizes
    int count = 0;
    bool header_written = false, finished = false;

    void fail(const std::string& what, int code) const {
        throw error(path.string() + ": " + what + (code ? ": " + av_text(code) : std::string()));
    }

    // Sends `f` (nullptr: flush) and writes every packet the encoder has ready.
    void encode(AVFrame* f) {
        int r = av().avcodec_send_frame(enc, f);
        if (r < 0) fail("cannot encode a frame", r);
        while ((r = av().avcodec_receive_packet(enc, packet)) >= 0) {
            av().av_packet_rescale_ts(packet, enc->time_base, stream->time_base);
            packet->stream_index = stream->index;
            const int w = av().av_interleaved_write_frame(fmt, packet);  // takes the packet's data
            if (w < 0) fail("cannot write the movie", w);
        }
        if (r != AVERROR(EAGAIN) && r != AVERROR_EOF) fail("cannot encode a frame", r);
    }

    // Frees only what was made: where FFmpeg's libraries did not load nothing was, and av() would
    // throw again, in the destructor (that was std::terminate, not the one-line error).
    void close_all() {
        free_io();
        if (fmt) av().avformat_free_context(fmt);
        fmt = nullptr;
        if (enc) av().avcodec_free_context(&enc);
        if (frame) av().av_frame_free(&frame);
        if (packet) av().av_packet_free(&packet);
        if (sws) av().sws_freeContext(sws);
        sws = nullptr;
    }

    // The custom AVIOContext and its buffer (which libavformat may have replaced) go; the
    // descriptor stays with `file`.
    void free_io() {
        if (!fmt || !fmt->pb) return;
        av().av_free(fmt->pb->buffer);
        fmt->pb->buffer = nullptr;
        av().avio_context_free(&fmt->pb);
    }

    void finalise() {
        encode(nullptr);
        const int r = av().av_write_trailer(fmt);
        if (r < 0) fail("cannot finish the movie", r);
        av().avio_flush(fmt->pb);
        if (fmt->pb->error < 0) fail("cannot write the movie", fmt->pb->error);
        free_io();
        file->commit();  // a checked close, then the rename into place
        finished = true;
    }

    // Without finalise, `file` removes the temporary as it goes (after close_all: the
    // AVIOContext writes to its descriptor).
    ~impl() { close_all(); }
};

movie_writer::movie_writer(const std::filesystem::path& path, int width, int height, const movie_settings& s)
    : impl_(std::make_unique<impl>()) {
    impl& m = *impl_;
    m.path = path;
    m.width = width;
    m.height = height;
    m.enc_w = width + (width & 1);
    m.enc_h = height + (height & 1);
    const container_kind k = kind_of(path);
    // FFmpeg's encoders report their settings on stderr at the default level; only errors are news.
    library_for(path, av).av_log_set_level(AV_LOG_ERROR);  // (loads the libraries: an error names the movie)
    if (width < 1 || height < 1) m.fail("cannot encode an empty frame", 0);
    // Checked at the edge (output::check, which the run plan calls): here only asserted.
    assert(s.fps >= 1 && s.fps <= 240);
    const int crf = s.crf.value_or(k.default_crf);
    assert(crf >= 0 && crf <= k.max_crf);

    int r = av().avformat_alloc_output_context2(&m.fmt, nullptr, k.format, path.c_str());
    if (r < 0 || !m.fmt) m.fail(std::string("cannot set up the ") + k.format + " container", r);
    const AVCodec* codec = av().avcodec_find_encoder_by_name(k.encoder);
    if (!codec) codec = av().avcodec_find_encoder(k.codec);
    if (!codec) m.fail(std::string("this FFmpeg has no ") + av().avcodec_get_name(k.codec) + " encoder", 0);
    m.stream = av().avformat_new_stream(m.fmt, nullptr);
    m.enc = av().avcodec_alloc_context3(codec);
    m.frame = av().av_frame_alloc();
    m.packet = av().av_packet_alloc();
    if (!m.stream || !m.enc || !m.frame || !m.packet) m.fail("out of memory setting up the encoder", 0);
    m.enc->width = m.enc_w;
    m.enc->height = m.enc_h;
    m.enc->pix_fmt = AV_PIX_FMT_YUV420P;
    m.enc->time_base = AVRational{1, s.fps};
    m.enc->framerate = AVRational{s.fps, 1};
    m.enc->gop_size = 2 * s.fps;
    m.enc->thread_count = 1;  // the encoder stays on the host's writer thread, off the nodes' cores
    // Full-range RGB to limited-range BT.601, tagged so that players convert back the same way.
    m.enc->color_range = AVCOL_RANGE_MPEG;
    m.enc->colorspace = AVCOL_SPC_BT470BG;
    m.enc->color_primaries = AVCOL_PRI_BT709;
    m.enc->color_trc = AVCOL_TRC_IEC61966_2_1;
    if (m.fmt->oformat->flags & AVFMT_GLOBALHEADER) m.enc->flags |= AV_CODEC_FLAG_GLOBAL_HEADER;
    const std::string crf_text = std::to_string(crf);
    av().av_opt_set(m.enc->priv_data, "crf", crf_text.c_str(), 0);
    if (k.codec == AV_CODEC_ID_H264) av().av_opt_set(m.enc->priv_data, "preset", "fast", 0);
    if (k.codec == AV_CODEC_ID_VP9) {
        m.enc->bit_rate = 0;  // constant quality
        av().av_opt_set(m.enc->priv_data, "deadline", "realtime", 0);
        av().av_opt_set(m.enc->priv_data, "cpu-used", "8", 0);
    }
    r = av().avcodec_open2(m.enc, codec, nullptr);
    if (r < 0) m.fail(std::string("cannot open the ") + codec->name + " encoder", r);
    r = av().avcodec_parameters_from_context(m.stream->codecpar, m.enc);
    if (r < 0) m.fail("cannot set up the movie stream", r);
    m.stream->time_base = m.enc->time_base;
    m.stream->avg_frame_rate = AVRational{s.fps, 1};
    m.frame->format = AV_PIX_FMT_YUV420P;
    m.frame->width = m.enc_w;
    m.frame->height = m.enc_h;
    r = av().av_frame_get_buffer(m.frame, 0);
    if (r < 0) m.fail("out of memory for a movie frame", r);
    m.sws = av().sws_getContext(m.enc_w, m.enc_h, AV_PIX_FMT_RGB24, m.enc_w, m.enc_h, AV_PIX_FMT_YUV420P, SWS_BILINEAR, nullptr, nullptr,
                           nullptr);
    if (!m.sws) m.fail("cannot set up the colour conversion", 0);
    m.file.emplace(path);  // O_EXCL | O_NOFOLLOW, a unique name (common/write_file.hpp)
    m.fd = m.file->fd();
    constexpr int io_buffer_bytes = 1 << 16;
    auto* buffer = static_cast<unsigned char*>(av().av_malloc(io_buffer_bytes));
    if (!buffer) m.fail("out of memory setting up the movie's output", 0);
    m.fmt->pb = av().avio_alloc_context(buffer, io_buffer_bytes, 1, &m.fd, nullptr, write_to_fd, seek_fd);
    if (!m.fmt->pb) {
        av().av_free(buffer);
        m.fail("out of memory setting up the movie's output", 0);
    }
    m.fmt->flags |= AVFMT_FLAG_CUSTOM_IO;  // avformat_free_context leaves the AVIOContext to free_io
    r = av().avformat_write_header(m.fmt, nullptr);
    if (r < 0) m.fail("cannot write the movie's header", r);
    m.header_written = true;
    m.padded.resize(static_cast<std::size_t>(m.enc_w) * static_cast<std::size_t>(m.enc_h) * 3);
}

movie_writer::~movie_writer() {
    if (!impl_ || impl_->finished || !impl_->header_written || impl_->count == 0) return;
    try {
        impl_->finalise();  // a playable movie of the frames that were done
    } catch (const std::exception&) {
        // The temporary goes with impl; no file appears under the final name.
    }
}

void movie_writer::add(const rgb_image& f) {
    impl& m = *impl_;
    if (f.width != m.width || f.height != m.height)
        m.fail("frame of " + std::to_string(f.width) + "x" + std::to_string(f.height) + ", the movie is " + std::to_string(m.width) +
                   "x" + std::to_string(m.height),
               0);
    const std::size_t row = static_cast<std::size_t>(m.width) * 3, prow = static_cast<std::size_t>(m.enc_w) * 3;
    for (int y = 0; y < m.enc_h; ++y) {
        const unsigned char* src = f.rgb.data() + static_cast<std::size_t>(std::min(y, m.height - 1)) * row;
        unsigned char* dst = m.padded.data() + static_cast<std::size_t>(y) * prow;
        std::memcpy(dst, src, row);
        if (m.enc_w > m.width) std::memcpy(dst + row, src + row - 3, 3);  // repeat the last column
    }
    int r = av().av_frame_make_writable(m.frame);
    if (r < 0) m.fail("out of memory for a movie frame", r);
    const uint8_t* planes[1] = {m.padded.data()};
    const int strides[1] = {static_cast<int>(prow)};
    av().sws_scale(m.sws, planes, strides, 0, m.enc_h, m.frame->data, m.frame->linesize);
    m.frame->pts = m.count;
    m.encode(m.frame);
    ++m.count;
}

void movie_writer::finish() {
    if (impl_->finished || impl_->count == 0) return;  // no frames: no movie (the temporary goes)
    impl_->finalise();
}

int movie_writer::frames() const { return impl_->count; }

}  // namespace tvvr::output
