// server/encode.cpp — JPEG through TurboJPEG's in-memory API, PNG through OpenImageIO's
// vector I/O proxy (no temporary file), raw as a copy.
#include "server/encode.hpp"
#include <OpenImageIO/filesystem.h>
#include <OpenImageIO/imageio.h>
#include <memory>
#include <stdexcept>
#include <turbojpeg.h>

namespace fluidray::server {

namespace {

constexpr int kPngFilterSub = 0x10; // libpng's PNG_FILTER_SUB (see kPngLevel)

struct TjHandle {
    tjhandle h;
    explicit TjHandle(tjhandle handle) : h(handle) {
        if (!h) throw std::runtime_error("jpeg: cannot create a TurboJPEG handle");
    }
    ~TjHandle() { tjDestroy(h); }
    TjHandle(const TjHandle&) = delete;
    TjHandle& operator=(const TjHandle&) = delete;
};

void check_size(int width, int height) {
    if (width <= 0 || height <= 0 || width > 16384 || height > 16384)
        throw std::runtime_error("encode: image size " + std::to_string(width) + "x" +
                                 std::to_string(height) + " is out of range");
}

std::vector<uint8_t> encode_jpeg(const uint8_t* rgba, int width, int height, int quality) {
    if (quality < 1 || quality > 100)
        throw std::runtime_error("jpeg: quality " + std::to_string(quality) + " is not in 1..100");
    TjHandle tj(tjInitCompress());
    unsigned char* out = nullptr;
    unsigned long size = 0;
    if (tjCompress2(tj.h, rgba, width, 0, height, TJPF_RGBA, &out, &size, TJSAMP_420, quality,
                    TJFLAG_FASTDCT) != 0) {
        std::string err = tjGetErrorStr2(tj.h);
        tjFree(out);
        throw std::runtime_error("jpeg: " + err);
    }
    std::vector<uint8_t> bytes(out, out + size);
    tjFree(out);
    return bytes;
}

std::vector<uint8_t> encode_png(const uint8_t* rgba, int width, int height, int level) {
    if (level < 0 || level > 9)
        throw std::runtime_error("png: level " + std::to_string(level) + " is not in 0..9");
    std::vector<unsigned char> buffer;
    OIIO::Filesystem::IOVecOutput proxy(buffer);
    OIIO::ImageSpec spec(width, height, 4, OIIO::TypeDesc::UINT8);
    spec.attribute("png:compressionLevel", level);
    spec.attribute("png:filter", kPngFilterSub);
    void* ptr = &proxy;
    spec.attribute("oiio:ioproxy", OIIO::TypeDesc::PTR, &ptr);
    auto out = OIIO::ImageOutput::create("frame.png");
    if (!out) throw std::runtime_error("png: no PNG writer in OpenImageIO");
    bool ok = out->open("frame.png", spec) &&
              out->write_image(OIIO::TypeDesc::UINT8, rgba);
    ok = out->close() && ok;
    if (!ok) throw std::runtime_error("png: " + out->geterror());
    return std::vector<uint8_t>(buffer.begin(), buffer.end());
}

} // namespace

const char* encoding_name(Encoding e) noexcept {
    switch (e) {
    case Encoding::Jpeg:
        return "jpeg";
    case Encoding::Png:
        return "png";
    case Encoding::Raw:
        return "raw";
    }
    return "unknown";
}

std::optional<Encoding> parse_encoding(const std::string& name) noexcept {
    for (Encoding e : {Encoding::Jpeg, Encoding::Png, Encoding::Raw})
        if (name == encoding_name(e)) return e;
    return std::nullopt;
}

std::vector<uint8_t> encode(const uint8_t* rgba, int width, int height, Encoding encoding,
                            int quality, int png_level) {
    check_size(width, height);
    if (!rgba) throw std::runtime_error("encode: no pixels");
    switch (encoding) {
    case Encoding::Jpeg:
        return encode_jpeg(rgba, width, height, quality);
    case Encoding::Png:
        return encode_png(rgba, width, height, png_level);
    case Encoding::Raw:
        return std::vector<uint8_t>(rgba, rgba + 4ull * width * height);
    }
    throw std::runtime_error("encode: unknown encoding");
}

std::vector<uint8_t> decode_jpeg(const std::vector<uint8_t>& bytes, int& width, int& height) {
    TjHandle tj(tjInitDecompress());
    int subsamp = 0, colorspace = 0;
    if (tjDecompressHeader3(tj.h, bytes.data(), bytes.size(), &width, &height, &subsamp,
                            &colorspace) != 0)
        throw std::runtime_error(std::string("jpeg: ") + tjGetErrorStr2(tj.h));
    check_size(width, height);
    std::vector<uint8_t> rgba(4ull * width * height);
    if (tjDecompress2(tj.h, bytes.data(), bytes.size(), rgba.data(), width, 0, height, TJPF_RGBA,
                      0) != 0)
        throw std::runtime_error(std::string("jpeg: ") + tjGetErrorStr2(tj.h));
    return rgba;
}

std::vector<uint8_t> decode_png(const std::vector<uint8_t>& bytes, int& width, int& height) {
    std::vector<uint8_t> copy(bytes);
    OIIO::Filesystem::IOMemReader proxy(copy.data(), copy.size());
    OIIO::ImageSpec config;
    void* ptr = &proxy;
    config.attribute("oiio:ioproxy", OIIO::TypeDesc::PTR, &ptr);
    auto in = OIIO::ImageInput::open("frame.png", &config);
    if (!in) throw std::runtime_error("png: " + OIIO::geterror());
    const OIIO::ImageSpec& spec = in->spec();
    width = spec.width;
    height = spec.height;
    check_size(width, height);
    if (spec.nchannels != 4) throw std::runtime_error("png: not an RGBA image");
    std::vector<uint8_t> rgba(4ull * width * height);
    if (!in->read_image(0, 0, 0, 4, OIIO::TypeDesc::UINT8, rgba.data()))
        throw std::runtime_error("png: " + in->geterror());
    return rgba;
}

} // namespace fluidray::server
