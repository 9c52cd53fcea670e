// abi_test.hpp — C++ helpers of the C ABI input tests (inputs.cpp, frame_fuzz.cpp): a context
// that keeps its image, images copied out of it, and their comparison. Public header only.
#pragma once
#include "fluidray/fluidray.h"
#include <algorithm>
#include <catch2/catch.hpp>
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <string>
#include <vector>

namespace abi_test {

// An RGBA8 image copied out of a context (the library's pointer is valid only until the next
// frame).
struct Image {
    int32_t width = 0, height = 0;
    std::vector<uint8_t> rgba;
    bool operator==(const Image& o) const {
        return width == o.width && height == o.height && rgba == o.rgba;
    }
    bool operator!=(const Image& o) const { return !(*this == o); }
    // Pixels that are not the white background (the surface or the spheres cover them).
    std::size_t covered() const {
        std::size_t c = 0;
        for (std::size_t k = 0; k + 4 <= rgba.size(); k += 4)
            c += rgba[k] != 255 || rgba[k + 1] != 255 || rgba[k + 2] != 255;
        return c;
    }
};

// Pixels in which two images of one size differ, and the largest byte difference.
struct ImageDiff {
    std::size_t pixels = 0;
    int max_byte = 0;
};
inline ImageDiff compare(const Image& a, const Image& b) {
    ImageDiff d;
    REQUIRE(a.rgba.size() == b.rgba.size());
    for (std::size_t p = 0; p + 4 <= a.rgba.size(); p += 4) {
        bool differs = false;
        for (std::size_t c = 0; c < 4; ++c) {
            const int delta = std::abs(int(a.rgba[p + c]) - int(b.rgba[p + c]));
            differs = differs || delta != 0;
            d.max_byte = std::max(d.max_byte, delta);
        }
        d.pixels += differs;
    }
    return d;
}

// A context without MPI and without files that keeps every image for fluidray_get_image. One
// OpenMP thread by default: images are the same for any count (inputs.cpp tests it), and on a
// loaded machine a team's barriers cost more than the work of these small frames.
class Context {
  public:
    explicit Context(int32_t width = 64, int32_t height = 48, const char* color_by = nullptr,
                     int32_t threads = 1) {
        fluidray_config config;
        REQUIRE(fluidray_config_init(&config) == FLUIDRAY_SUCCESS);
        config.width = width;
        config.height = height;
        config.threads = threads;
        config.keep_image = 1;
        config.color_by = color_by;
        REQUIRE(fluidray_context_create(&config, &ctx_) == FLUIDRAY_SUCCESS);
    }
    ~Context() {
        if (ctx_) fluidray_context_destroy(ctx_);
    }
    Context(const Context&) = delete;
    Context& operator=(const Context&) = delete;

    fluidray_context get() const { return ctx_; }
    fluidray_status execute(const fluidray_frame& frame) { return fluidray_execute(ctx_, &frame); }
    // The last error (reading clears it).
    std::string error() { return fluidray_get_last_error(ctx_); }
    Image image() {
        const uint8_t* rgba = nullptr;
        Image img;
        REQUIRE(fluidray_get_image(ctx_, &rgba, &img.width, &img.height) == FLUIDRAY_SUCCESS);
        REQUIRE(rgba != nullptr);
        img.rgba.assign(rgba, rgba + 4 * static_cast<std::size_t>(img.width) * img.height);
        return img;
    }
    // Executes a frame that must succeed and returns its image.
    Image render(const fluidray_frame& frame) {
        const fluidray_status s = execute(frame);
        INFO("fluidray_execute: " << fluidray_status_string(s) << " " << error());
        REQUIRE(s == FLUIDRAY_SUCCESS);
        return image();
    }

  private:
    fluidray_context ctx_ = nullptr;
};

} // namespace abi_test
