// OpenEXR frames: half RGBA, premultiplied, with tvvr's attributes in the header.
#include <ImfDoubleAttribute.h>
#include <ImfFloatAttribute.h>
#include <ImfHeader.h>
#include <ImfIntAttribute.h>
#include <ImfRgbaFile.h>
#include <ImfStringAttribute.h>
#include <ImfVecAttribute.h>

#include <sstream>
#include <vector>

#include "common/error.hpp"
#include "common/memory.hpp"
#include "common/stream_text.hpp"
#include "output/frame.hpp"

#include <IexBaseExc.h>
#include <ImfIO.h>

#include <cstring>
#include "output/write_file.hpp"

namespace tvvr::output {
namespace {

std::string camera_text(const tvvr::camera_params& c) {
    std::ostringstream s;
    s << "azimuth=" << c.azimuth_deg << " elevation=" << c.elevation_deg << " distance=" << c.distance << " fov=" << c.fov_deg
      << " ortho=" << (c.ortho ? 1 : 0) << " roll=" << c.roll_deg << " zoom=" << c.zoom << " up=" << c.up[0] << "," << c.up[1]
      << "," << c.up[2] << " image=" << c.width << "x" << c.height;
    if (c.focus) s << " focus=" << (*c.focus)[0] << "," << (*c.focus)[1] << "," << (*c.focus)[2];
    return text_of(s);
}

// An Imf::OStream into a growing buffer.
class memory_ostream final : public Imf::OStream {
public:
    explicit memory_ostream(const char* name) : Imf::OStream(name) {}
    void write(const char c[], int n) override {
        const auto end = pos_ + static_cast<std::uint64_t>(n);
        if (end > buf_.size()) buf_.resize(end);
        std::memcpy(buf_.data() + pos_, c, static_cast<std::size_t>(n));
        pos_ = end;
    }
    std::uint64_t tellp() override { return pos_; }
    void seekp(std::uint64_t pos) override { pos_ = pos; }
    const std::vector<char>& bytes() const { return buf_; }

private:
    std::vector<char> buf_;
    std::uint64_t pos_ = 0;
};

// An Imf::IStream over an encoding in memory, to read it back.
class memory_istream final : public Imf::IStream {
public:
    memory_istream(const char* name, const std::vector<char>& bytes) : Imf::IStream(name), bytes_(bytes) {}
    bool read(char c[], int n) override {
        if (n < 0 || pos_ + static_cast<std::uint64_t>(n) > bytes_.size()) throw IEX_NAMESPACE::InputExc("unexpected end of the encoding");
        std::memcpy(c, bytes_.data() + pos_, static_cast<std::size_t>(n));
        pos_ += static_cast<std::uint64_t>(n);
        return pos_ < bytes_.size();
    }
    std::uint64_t tellg() override { return pos_; }
    void seekg(std::uint64_t pos) override { pos_ = pos; }

private:
    const std::vector<char>& bytes_;
    std::uint64_t pos_ = 0;
};

}  // namespace

void write_exr(const std::filesystem::path& path, const tvvr::image& frame, const frame_attributes& attrs) {
    if (frame.width < 1 || frame.height < 1 || frame.rgba.size() != frame.pixels() * 4)
        throw error(path.string() + ": cannot write an empty or malformed frame");
    write_via_temporary(path, [&](int fd) {
        Imf::Header h(frame.width, frame.height);
        h.compression() = Imf::ZIP_COMPRESSION;
        h.insert("tvvr.timeStep", Imf::IntAttribute(attrs.time_step));
        h.insert("tvvr.frameIndex", Imf::IntAttribute(attrs.frame_index));
        h.insert("tvvr.sourceFile", Imf::StringAttribute(attrs.source_file));
        h.insert("tvvr.camera", Imf::StringAttribute(camera_text(attrs.camera)));
        h.insert("tvvr.azimuth", Imf::FloatAttribute(static_cast<float>(attrs.camera.azimuth_deg)));
        h.insert("tvvr.elevation", Imf::FloatAttribute(static_cast<float>(attrs.camera.elevation_deg)));
        h.insert("tvvr.distance", Imf::FloatAttribute(static_cast<float>(attrs.camera.distance)));
        h.insert("tvvr.fov", Imf::FloatAttribute(static_cast<float>(attrs.camera.fov_deg)));
        h.insert("tvvr.roll", Imf::FloatAttribute(static_cast<float>(attrs.camera.roll_deg)));
        h.insert("tvvr.zoom", Imf::FloatAttribute(static_cast<float>(attrs.camera.zoom)));
        if (attrs.camera.focus)
            h.insert("tvvr.focus", Imf::V3dAttribute(Imath::V3d((*attrs.camera.focus)[0], (*attrs.camera.focus)[1], (*attrs.camera.focus)[2])));
        if (attrs.time) h.insert("tvvr.time", Imf::DoubleAttribute(*attrs.time));
        if (!attrs.time_label.empty()) h.insert("tvvr.timeLabel", Imf::StringAttribute(attrs.time_label));
        if (!attrs.transfer_function.empty()) h.insert("tvvr.transferFunction", Imf::StringAttribute(attrs.transfer_function));
        h.insert("tvvr.rangeMin", Imf::DoubleAttribute(attrs.range_lo));
        h.insert("tvvr.rangeMax", Imf::DoubleAttribute(attrs.range_hi));
        h.insert("tvvr.range", Imf::StringAttribute(attrs.range_per_step ? "per-step" : "series"));
        if (!attrs.title.empty()) h.insert("tvvr.title", Imf::StringAttribute(attrs.title));
        std::vector<Imf::Rgba> px = allocating("the pixels of an EXR frame", 8 * static_cast<std::uint64_t>(frame.pixels()),
                                               [&] { return std::vector<Imf::Rgba>(frame.pixels()); });
        for (std::size_t i = 0; i < px.size(); ++i)
            px[i] = Imf::Rgba(frame.rgba[4 * i], frame.rgba[4 * i + 1], frame.rgba[4 * i + 2], frame.rgba[4 * i + 3]);
        // Encoded in memory first: RgbaOutputFile writes its line-offset table in its destructor,
        // which swallows errors, so writing to the file directly can leave a truncated frame that
        // looks complete when the disk fills. The bytes then go out with checked writes.
        memory_ostream mem(path.c_str());
        try {
            Imf::RgbaOutputFile out(mem, h, Imf::WRITE_RGBA);
            out.setFrameBuffer(px.data(), 1, static_cast<std::size_t>(frame.width));
            out.writePixels(frame.height);
        } catch (const std::bad_alloc&) {
            throw error(path.string() + ": not enough memory for encoding the EXR frame: " +
                        std::to_string(8 * static_cast<std::uint64_t>(frame.pixels())) + " bytes of pixels and its encoding");
        } catch (const std::exception& e) {
            // Into memory, from a frame and header that are valid by construction, the one way
            // to fail is memory; OpenEXR reports some of those as its own errors ("Cannot open
            // image file ... File output failed.").
            throw error(path.string() + ": not enough memory for encoding the EXR frame (OpenEXR: " + e.what() + ")");
        }
        // OpenEXR 3.1 can lose an allocation failure inside its encoder and return normally with
        // scan lines left out (where it loses it was not traced): the allocation-failure sweeps
        // of session 10 found such frames renamed into place (8805 bytes of 15458, "scan line 64
        // is missing"). So the encoding is read back before it is written: its header and
        // line-offset table (no pixels decoded: microseconds), and every line there. Encoding
        // into memory does no I/O, so what is left out was left out for want of memory.
        bool complete = false;
        try {
            memory_istream back(path.c_str(), mem.bytes());
            Imf::RgbaInputFile check(back);
            complete = check.isComplete();
        } catch (const std::bad_alloc&) {
            throw error(path.string() + ": not enough memory for reading back the EXR frame's encoding");
        } catch (const std::exception& e) {
            throw error(path.string() + ": cannot write EXR: its encoding does not read back: " + e.what());
        }
        if (!complete)
            throw error(path.string() + ": not enough memory for encoding the EXR frame: the encoder left scan lines out");
        write_parts_to(fd, {std::as_bytes(std::span(mem.bytes()))}, path);
    });
}

exr_frame read_exr(const std::filesystem::path& path) {
    try {
        Imf::RgbaInputFile in(path.c_str());
        if (!in.isComplete()) throw error(path.string() + ": EXR is incomplete (missing scan lines)");
        const auto dw = in.dataWindow();
        const int w = dw.max.x - dw.min.x + 1, h = dw.max.y - dw.min.y + 1;
        std::vector<Imf::Rgba> px(static_cast<std::size_t>(w) * static_cast<std::size_t>(h));
        in.setFrameBuffer(px.data() - dw.min.x - static_cast<std::ptrdiff_t>(dw.min.y) * w, 1, static_cast<std::size_t>(w));
        in.readPixels(dw.min.y, dw.max.y);
        exr_frame f;
        f.image = tvvr::image(w, h);
        for (std::size_t i = 0; i < px.size(); ++i) {
            f.image.rgba[4 * i] = px[i].r;
            f.image.rgba[4 * i + 1] = px[i].g;
            f.image.rgba[4 * i + 2] = px[i].b;
            f.image.rgba[4 * i + 3] = px[i].a;
        }
        const auto& hd = in.header();
        if (auto* a = hd.findTypedAttribute<Imf::IntAttribute>("tvvr.timeStep")) f.attributes.time_step = a->value();
        if (auto* a = hd.findTypedAttribute<Imf::IntAttribute>("tvvr.frameIndex")) f.attributes.frame_index = a->value();
        if (auto* a = hd.findTypedAttribute<Imf::StringAttribute>("tvvr.sourceFile")) f.attributes.source_file = a->value();
        if (auto* a = hd.findTypedAttribute<Imf::FloatAttribute>("tvvr.azimuth")) f.attributes.camera.azimuth_deg = a->value();
        if (auto* a = hd.findTypedAttribute<Imf::FloatAttribute>("tvvr.elevation")) f.attributes.camera.elevation_deg = a->value();
        if (auto* a = hd.findTypedAttribute<Imf::FloatAttribute>("tvvr.distance")) f.attributes.camera.distance = a->value();
        if (auto* a = hd.findTypedAttribute<Imf::FloatAttribute>("tvvr.fov")) f.attributes.camera.fov_deg = a->value();
        if (auto* a = hd.findTypedAttribute<Imf::FloatAttribute>("tvvr.roll")) f.attributes.camera.roll_deg = a->value();
        if (auto* a = hd.findTypedAttribute<Imf::FloatAttribute>("tvvr.zoom")) f.attributes.camera.zoom = a->value();
        if (auto* a = hd.findTypedAttribute<Imf::V3dAttribute>("tvvr.focus"))
            f.attributes.camera.focus = std::array<double, 3>{a->value().x, a->value().y, a->value().z};
        if (auto* a = hd.findTypedAttribute<Imf::DoubleAttribute>("tvvr.time")) f.attributes.time = a->value();
        if (auto* a = hd.findTypedAttribute<Imf::StringAttribute>("tvvr.timeLabel")) f.attributes.time_label = a->value();
        if (auto* a = hd.findTypedAttribute<Imf::StringAttribute>("tvvr.transferFunction")) f.attributes.transfer_function = a->value();
        if (auto* a = hd.findTypedAttribute<Imf::DoubleAttribute>("tvvr.rangeMin")) f.attributes.range_lo = a->value();
        if (auto* a = hd.findTypedAttribute<Imf::DoubleAttribute>("tvvr.rangeMax")) f.attributes.range_hi = a->value();
        if (auto* a = hd.findTypedAttribute<Imf::StringAttribute>("tvvr.range")) f.attributes.range_per_step = a->value() == "per-step";
        if (auto* a = hd.findTypedAttribute<Imf::StringAttribute>("tvvr.title")) f.attributes.title = a->value();
        f.attributes.camera.width = w;
        f.attributes.camera.height = h;
        return f;
    } catch (const tvvr::error&) {
        throw;
    } catch (const std::bad_alloc&) {
        throw;  // the machine's trouble, not the file's (is_valid_frame must not call it bad)
    } catch (const std::exception& e) {
        throw error(path.string() + ": cannot read EXR: " + e.what());
    }
}

}  // namespace tvvr::output
