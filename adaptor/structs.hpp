// Extensible C structs (fluidray_config, fluidray_frame, fluidray_info, fluidray_command): checks
// a caller's struct_size, copies the prefix it covers over the library's defaults, and writes back
// only the bytes the caller has. Adding a field to one of the structs needs no change here.
#pragma once
#include "fluidray/error.hpp"
#include "fluidray/fluidray.h"
#include <algorithm>
#include <cstdint>
#include <cstring>
#include <string>

namespace fluidray::detail {

// Sizes of the first version of each struct that carries struct_size (ABI 2, API 0.2; the
// command since API 0.3); a smaller size cannot come from any header and is rejected, a size
// between it and sizeof is an older header's struct.
constexpr uint32_t config_size_v2 = 168;
constexpr uint32_t frame_size_v2 = 216;
constexpr uint32_t info_size_v2 = 128;
constexpr uint32_t command_size_v1 = 88;
static_assert(sizeof(fluidray_config) >= config_size_v2, "fields are only appended");
static_assert(sizeof(fluidray_frame) >= frame_size_v2, "fields are only appended");
static_assert(sizeof(fluidray_info) >= info_size_v2, "fields are only appended");
static_assert(sizeof(fluidray_command) >= command_size_v1, "fields are only appended");

// Throws Error(Stage::Adaptor) unless size could be the struct_size of the named struct: at
// least `first`, at most FLUIDRAY_STRUCT_SIZE_MAX and a multiple of 8 (every struct holds
// 8-byte members). `what` names the field ("frame->struct_size"), `init` the function to use.
void check_struct_size(uint32_t size, uint32_t first, const char* what, const char* init);

// The struct at `in` as this library knows it: the caller's struct_size bytes over `defaults`.
// Bytes beyond the known struct (fields of a newer header) must be 0, their default.
template <class T>
T read_struct(const T* in, const T& defaults, uint32_t first, const char* what, const char* init) {
    uint32_t size = 0;
    std::memcpy(&size, in, sizeof size);
    check_struct_size(size, first, what, init);
    T out = defaults;
    std::memcpy(&out, in, std::min<std::size_t>(size, sizeof(T)));
    const unsigned char* bytes = reinterpret_cast<const unsigned char*>(in);
    for (std::size_t i = sizeof(T); i < size; ++i)
        if (bytes[i] != 0)
            throw Error(Stage::Adaptor,
                        std::string(what) + " is " + std::to_string(size) + " and byte " +
                            std::to_string(i) + " is set, but this library (ABI " +
                            std::to_string(FLUIDRAY_ABI_VERSION) + ") knows only " +
                            std::to_string(sizeof(T)) + " bytes; newer fields must stay 0 here");
    out.struct_size = static_cast<uint32_t>(sizeof(T));
    return out;
}

// Writes `value` into the caller's struct of `size` bytes (checked): the known prefix, zeros
// beyond it, and struct_size = size.
template <class T>
void write_struct(T* out, uint32_t size, const T& value, uint32_t first, const char* what,
                  const char* init) {
    check_struct_size(size, first, what, init);
    unsigned char* bytes = reinterpret_cast<unsigned char*>(out);
    std::memset(bytes, 0, size);
    std::memcpy(bytes, &value, std::min<std::size_t>(size, sizeof(T)));
    std::memcpy(bytes, &size, sizeof size);
}

} // namespace fluidray::detail
