// Images with OpenImageIO: RGBA8 PNG and single-channel float depth (EXR), written to a
// temporary file in the destination folder and renamed, so a half image never exists.
#include "fluidray/error.hpp"
#include "fluidray/io.hpp"
#include <OpenImageIO/imageio.h>
#include <cstdio>
#include <filesystem>
#include <unistd.h>

namespace fluidray {

namespace {

namespace fs = std::filesystem;

[[noreturn]] void fail(const std::string& path, const std::string& m) {
    throw Error(Stage::IO, path + ": " + m);
}

// Same folder and extension (the extension picks the OpenImageIO writer), hidden name.
fs::path temp_path_for(const fs::path& p) {
    const fs::path dir = p.has_parent_path() ? p.parent_path() : fs::path(".");
    return dir /
           ("." + p.stem().string() + ".tmp" + std::to_string(::getpid()) + p.extension().string());
}

void write_atomically(const std::string& path, const OIIO::ImageSpec& spec, OIIO::TypeDesc type,
                      const void* pixels) {
    check_image_path(path);
    const fs::path tmp = temp_path_for(path);
    auto out = OIIO::ImageOutput::create(path);
    if (!out) fail(path, "no image writer for this file extension");
    bool ok = out->open(tmp.string(), spec) && out->write_image(type, pixels);
    ok = out->close() && ok;
    std::string err = out->geterror();
    out.reset();
    std::error_code ec;
    if (ok) fs::rename(tmp, path, ec);
    if (!ok || ec) {
        fs::remove(tmp, ec);
        fail(path, "cannot write image" + (err.empty() ? std::string() : ": " + err));
    }
}

} // namespace

void write_text(const std::string& path, const std::string& text) {
    const fs::path p(path);
    const fs::path dir = p.has_parent_path() ? p.parent_path() : fs::path(".");
    std::error_code ec;
    if (!fs::is_directory(dir, ec)) fail(path, "folder '" + dir.string() + "' does not exist");
    const fs::path tmp = dir / ("." + p.filename().string() + ".tmp" + std::to_string(::getpid()));
    std::FILE* f = std::fopen(tmp.c_str(), "wb");
    if (!f) fail(path, "cannot open a temporary file for writing");
    bool ok = std::fwrite(text.data(), 1, text.size(), f) == text.size();
    ok = (std::fclose(f) == 0) && ok;
    if (ok) fs::rename(tmp, p, ec);
    if (!ok || ec) {
        fs::remove(tmp, ec);
        fail(path, "cannot write file");
    }
}

void check_image_path(const std::string& path) {
    const fs::path p(path);
    if (p.filename().empty()) fail(path, "is not a file name");
    const fs::path dir = p.has_parent_path() ? p.parent_path() : fs::path(".");
    std::error_code ec;
    if (!fs::is_directory(dir, ec)) fail(path, "folder '" + dir.string() + "' does not exist");
    if (fs::is_directory(p, ec)) fail(path, "is a directory");
    if (!OIIO::ImageOutput::create(path))
        fail(path, "no image writer for the extension '" + p.extension().string() + "'");
}

void write_image(const std::string& path, const Image& image) {
    if (image.width <= 0 || image.height <= 0 ||
        image.rgba.size() !=
            4u * static_cast<std::size_t>(image.width) * static_cast<std::size_t>(image.height))
        fail(path, "image has no RGBA8 pixels of its size");
    OIIO::ImageSpec spec(image.width, image.height, 4, OIIO::TypeDesc::UINT8);
    // Our alpha is straight (not premultiplied): OIIO must not divide colours by it.
    spec.attribute("oiio:UnassociatedAlpha", 1);
    write_atomically(path, spec, OIIO::TypeDesc::UINT8, image.rgba.data());
}

void write_depth(const std::string& path, const Image& image) {
    if (image.width <= 0 || image.height <= 0 ||
        image.depth.size() !=
            static_cast<std::size_t>(image.width) * static_cast<std::size_t>(image.height))
        fail(path, "image has no depth channel of its size");
    OIIO::ImageSpec spec(image.width, image.height, 1, OIIO::TypeDesc::FLOAT);
    spec.channelnames = {"Z"};
    write_atomically(path, spec, OIIO::TypeDesc::FLOAT, image.depth.data());
}

Image read_depth(const std::string& path) {
    auto in = OIIO::ImageInput::open(path);
    if (!in) fail(path, "cannot read depth image: " + OIIO::geterror());
    const OIIO::ImageSpec& spec = in->spec();
    int channel = 0;
    for (int c = 0; c < spec.nchannels; ++c)
        if (spec.channelnames[static_cast<std::size_t>(c)] == "Z") channel = c;
    Image img;
    img.width = spec.width;
    img.height = spec.height;
    img.depth.resize(static_cast<std::size_t>(img.width) * static_cast<std::size_t>(img.height));
    if (!in->read_image(0, 0, channel, channel + 1, OIIO::TypeDesc::FLOAT, img.depth.data()))
        fail(path, "cannot read depth image: " + in->geterror());
    in->close();
    return img;
}

Image read_image(const std::string& path) {
    OIIO::ImageSpec config;
    config.attribute("oiio:UnassociatedAlpha", 1);
    auto in = OIIO::ImageInput::open(path, &config);
    if (!in) fail(path, "cannot read image: " + OIIO::geterror());
    const OIIO::ImageSpec& spec = in->spec();
    const int nc = spec.nchannels;
    if (nc < 1) fail(path, "image has no channels");
    Image img;
    img.width = spec.width;
    img.height = spec.height;
    const std::size_t n =
        static_cast<std::size_t>(img.width) * static_cast<std::size_t>(img.height);
    std::vector<uint8_t> raw(n * static_cast<std::size_t>(nc));
    if (!in->read_image(0, 0, 0, nc, OIIO::TypeDesc::UINT8, raw.data()))
        fail(path, "cannot read image: " + in->geterror());
    in->close();
    // Grey, grey+alpha and RGB are widened to RGBA (opaque when there is no alpha).
    img.rgba.resize(4 * n);
    for (std::size_t i = 0; i < n; ++i) {
        const uint8_t* p = &raw[i * static_cast<std::size_t>(nc)];
        uint8_t* q = &img.rgba[4 * i];
        if (nc >= 3) {
            q[0] = p[0], q[1] = p[1], q[2] = p[2];
            q[3] = nc >= 4 ? p[3] : 255;
        } else {
            q[0] = q[1] = q[2] = p[0];
            q[3] = nc == 2 ? p[1] : 255;
        }
    }
    return img;
}

} // namespace fluidray
