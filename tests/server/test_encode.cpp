// tests/server/test_encode.cpp — the three encodings round-trip through their decoders.
#include "server/encode.hpp"
#include <catch2/catch.hpp>
#include <cstdlib>
#include <random>

using namespace fluidray::server;

namespace {

// A smooth image with a sharp disc: what a rendered fluid frame roughly looks like.
std::vector<uint8_t> test_image(int w, int h) {
    std::vector<uint8_t> rgba(4ull * w * h);
    for (int y = 0; y < h; ++y)
        for (int x = 0; x < w; ++x) {
            uint8_t* p = &rgba[4ull * (y * w + x)];
            const bool disc = (x - w / 2) * (x - w / 2) + (y - h / 2) * (y - h / 2) < h * h / 9;
            p[0] = disc ? 60 : static_cast<uint8_t>(255 * x / w);
            p[1] = disc ? 120 : static_cast<uint8_t>(255 * y / h);
            p[2] = disc ? 220 : 128;
            p[3] = 255;
        }
    return rgba;
}

double mean_abs_error(const std::vector<uint8_t>& a, const std::vector<uint8_t>& b) {
    double sum = 0;
    for (std::size_t i = 0; i < a.size(); ++i) sum += std::abs(int(a[i]) - int(b[i]));
    return sum / static_cast<double>(a.size());
}

} // namespace

TEST_CASE("encode: raw and PNG are lossless, JPEG is close and smaller", "[server]") {
    const int w = 96, h = 64;
    const auto img = test_image(w, h);
    const auto raw = encode(img.data(), w, h, Encoding::Raw, 80);
    CHECK(raw == img);

    int pw = 0, ph = 0;
    const auto png = encode(img.data(), w, h, Encoding::Png, 80);
    CHECK(png.size() < img.size());
    CHECK(decode_png(png, pw, ph) == img);
    CHECK((pw == w && ph == h));

    int jw = 0, jh = 0;
    const auto jpeg = encode(img.data(), w, h, Encoding::Jpeg, 90);
    const auto back = decode_jpeg(jpeg, jw, jh);
    CHECK((jw == w && jh == h));
    // Measured 1.6 (alpha exact, colours within a few levels) at quality 90.
    CHECK(mean_abs_error(back, img) < 4.0);
    const auto small = encode(img.data(), w, h, Encoding::Jpeg, 10);
    CHECK(small.size() < jpeg.size());
}

TEST_CASE("encode: bad sizes, quality and data are errors", "[server]") {
    const auto img = test_image(8, 8);
    CHECK_THROWS_WITH(encode(img.data(), 0, 8, Encoding::Png, 80),
                      Catch::Contains("out of range"));
    CHECK_THROWS_WITH(encode(img.data(), 8, 8, Encoding::Jpeg, 0), Catch::Contains("quality"));
    CHECK_THROWS_WITH(encode(img.data(), 8, 8, Encoding::Jpeg, 101), Catch::Contains("quality"));
    int w, h;
    std::vector<uint8_t> junk(100);
    std::mt19937 rng(3);
    for (auto& b : junk) b = static_cast<uint8_t>(rng());
    CHECK_THROWS(decode_jpeg(junk, w, h));
    CHECK_THROWS(decode_png(junk, w, h));
    CHECK(parse_encoding("jpeg") == Encoding::Jpeg);
    CHECK(!parse_encoding("gif"));
}
