// server/encode.hpp — turns an RGBA8 frame into the bytes a client receives: JPEG (TurboJPEG),
// PNG (OpenImageIO writing to memory) or the raw pixels.
#pragma once
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

namespace fluidray::server {

// Image encodings on the wire; the names are the protocol's ("jpeg", "png", "raw").
enum class Encoding : int {
    Jpeg = 0, // lossy, 4:2:0 chroma, alpha dropped; the fast one for live viewing
    Png = 1,  // lossless RGBA8
    Raw = 2,  // RGBA8 rows, row 0 at the top, 4 * width * height bytes
};

const char* encoding_name(Encoding e) noexcept;
std::optional<Encoding> parse_encoding(const std::string& name) noexcept;

// PNG is written with libpng's SUB filter (instead of its adaptive choice, 2.4x slower on a
// rendered frame for 1 % fewer bytes) and zlib level 1: on a 960x540 dam-break frame that is
// 2.1x faster than level 6 for 23 % more bytes (bench/results/server_encode.json); a live
// stream wants the speed, and JPEG is the encoding for it anyway.
constexpr int kPngLevel = 1;

// Encodes `rgba` (4 * width * height bytes, row 0 at the top). quality (1..100) is used by
// JPEG only, png_level (zlib, 0..9) by PNG only. Throws std::runtime_error naming the encoder
// when the input or the encoder fails.
std::vector<uint8_t> encode(const uint8_t* rgba, int width, int height, Encoding encoding,
                            int quality, int png_level = kPngLevel);

// Decoders for tests and clients: back to RGBA8 (JPEG gives alpha 255). Throw on bad data.
std::vector<uint8_t> decode_jpeg(const std::vector<uint8_t>& bytes, int& width, int& height);
std::vector<uint8_t> decode_png(const std::vector<uint8_t>& bytes, int& width, int& height);

} // namespace fluidray::server
