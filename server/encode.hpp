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

// Encodes `rgba` (4 * width * height bytes, row 0 at the top). quality (1..100) is used by
// JPEG only. Throws std::runtime_error naming the encoder when the input or the encoder fails.
std::vector<uint8_t> encode(const uint8_t* rgba, int width, int height, Encoding encoding,
                            int quality);

// Decoders for tests and clients: back to RGBA8 (JPEG gives alpha 255). Throw on bad data.
std::vector<uint8_t> decode_jpeg(const std::vector<uint8_t>& bytes, int& width, int& height);
std::vector<uint8_t> decode_png(const std::vector<uint8_t>& bytes, int& width, int& height);

} // namespace fluidray::server
