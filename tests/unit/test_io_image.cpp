// Image files: PNG RGBA8 and EXR float depth round trips (+inf kept), atomic writes that
// leave nothing behind on failure, and clear errors.
#include "fluidray/error.hpp"
#include "fluidray/io.hpp"
#include <catch2/catch.hpp>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <limits>
#include <random>

using namespace fluidray;
namespace fs = std::filesystem;

namespace {

// A fresh folder under the test's working directory.
fs::path scratch(const std::string& name) {
    const fs::path d = fs::path("io_image_scratch") / name;
    fs::remove_all(d);
    fs::create_directories(d);
    return d;
}

Image pattern(int w, int h, uint32_t seed) {
    Image img;
    img.width = w;
    img.height = h;
    img.rgba.resize(4u * w * h);
    img.depth.resize(static_cast<std::size_t>(w) * h);
    std::mt19937 rng(seed);
    for (auto& c : img.rgba)
        c = static_cast<uint8_t>(rng() & 0xff);
    std::uniform_real_distribution<float> u(0.0f, 100.0f);
    for (std::size_t i = 0; i < img.depth.size(); ++i)
        img.depth[i] = (i % 7 == 0) ? std::numeric_limits<float>::infinity() : u(rng);
    return img;
}

} // namespace

TEST_CASE("PNG round trip keeps RGBA8 exactly, straight alpha included", "[io][image]") {
    const uint32_t seed = 1234;
    INFO("seed " << seed);
    const fs::path d = scratch("png");
    const Image img = pattern(37, 23, seed);
    const std::string path = (d / "a.png").string();
    write_image(path, img);
    const Image back = read_image(path);
    REQUIRE(back.width == 37);
    REQUIRE(back.height == 23);
    REQUIRE(back.rgba == img.rgba);
    // Only the final file remains: the temporary was renamed.
    CHECK(std::distance(fs::directory_iterator(d), fs::directory_iterator()) == 1);
}

TEST_CASE("EXR depth round trip keeps floats and +inf", "[io][image]") {
    const uint32_t seed = 99;
    INFO("seed " << seed);
    const fs::path d = scratch("exr");
    const Image img = pattern(31, 17, seed);
    const std::string path = (d / "depth.exr").string();
    write_depth(path, img);
    const Image back = read_depth(path);
    REQUIRE(back.width == 31);
    REQUIRE(back.height == 17);
    REQUIRE(back.depth.size() == img.depth.size());
    for (std::size_t i = 0; i < img.depth.size(); ++i) {
        if (std::isinf(img.depth[i])) {
            REQUIRE(std::isinf(back.depth[i]));
            REQUIRE(back.depth[i] > 0);
        } else {
            REQUIRE(back.depth[i] == img.depth[i]);
        }
    }
    CHECK(std::distance(fs::directory_iterator(d), fs::directory_iterator()) == 1);
}

TEST_CASE("image writes fail cleanly and leave no file", "[io][image][errors]") {
    const fs::path d = scratch("errors");
    const Image img = pattern(4, 4, 5);
    auto require_error = [](auto&& f, const std::string& needle) {
        try {
            f();
            FAIL("expected an error mentioning '" << needle << "'");
        } catch (const Error& e) {
            INFO(e.what());
            CHECK(e.stage() == Stage::IO);
            CHECK(std::string(e.what()).find(needle) != std::string::npos);
        }
    };
    require_error([&] { write_image((d / "missing_dir" / "a.png").string(), img); },
                  "does not exist");
    require_error([&] { write_image((d / "a.unknownext").string(), img); }, "no image writer");
    Image bad = img;
    bad.rgba.resize(3);
    require_error([&] { write_image((d / "bad.png").string(), bad); }, "RGBA8");
    bad = img;
    bad.depth.clear();
    require_error([&] { write_depth((d / "bad.exr").string(), bad); }, "depth");
    require_error([&] { read_depth((d / "none.exr").string()); }, "cannot read");
    require_error([&] { read_image((d / "none.png").string()); }, "cannot read");
    CHECK(fs::is_empty(d));
    REQUIRE_NOTHROW(check_image_path((d / "ok.png").string()));
}

TEST_CASE("write_text replaces a file atomically", "[io]") {
    const fs::path d = scratch("text");
    const std::string path = (d / "stats.json").string();
    write_text(path, "{\"a\": 1}\n");
    write_text(path, "{\"a\": 2}\n");
    std::ifstream in(path);
    std::string s((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    CHECK(s == "{\"a\": 2}\n");
    CHECK(std::distance(fs::directory_iterator(d), fs::directory_iterator()) == 1);
    REQUIRE_THROWS_AS(write_text((d / "nope" / "x.json").string(), "x"), Error);
}
