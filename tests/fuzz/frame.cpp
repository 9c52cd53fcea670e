// libFuzzer target for the C ABI's frame checks: the input bytes are decoded into a
// fluidray_frame (counts, types, strides, components, flags, values, attributes, neighbour
// lists, struct_size) whose arrays each live in their own exactly sized buffer, and
// fluidray_execute checks it (and with FUZZ_FRAME_RENDER=1 renders some into a kept 8x6 image).
// Every frame must give a status and a message or an image, never a crash, a read past what the
// frame describes (ASan), undefined behaviour (UBSan) or a leak.
#include "fluidray/fluidray.h"
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <limits>
#include <memory>
#include <new>
#include <string>
#include <vector>

namespace {

fluidray_context ctx = nullptr;
bool verbose = false;     // FUZZ_FRAME_VERBOSE=1: print each call's status and message
bool render_some = false; // FUZZ_FRAME_RENDER=1: render some frames too (see below)
constexpr int32_t width = 8, height = 6;

[[noreturn]] void broken(const std::string& what) {
    std::fprintf(stderr, "fuzz frame: %s\n", what.c_str());
    std::abort();
}

// The input as a stream of choices; zeros once it is used up, so every input decodes.
class Bytes {
  public:
    Bytes(const uint8_t* p, std::size_t n) : p_(p), n_(n) {}
    uint8_t u8() { return i_ < n_ ? p_[i_++] : 0; }
    template <typename T, std::size_t N> T pick(const T (&table)[N]) { return table[u8() % N]; }

  private:
    const uint8_t* p_;
    std::size_t n_, i_ = 0;
};

constexpr double k_inf = std::numeric_limits<double>::infinity();
constexpr double k_nan = std::numeric_limits<double>::quiet_NaN();
constexpr int64_t i64_min = std::numeric_limits<int64_t>::min();
constexpr int64_t i64_max = std::numeric_limits<int64_t>::max();

// Bytes per scalar of a type code as the caller stores it; unknown codes get 8 so that a
// buffer is never smaller than anything the library could read for a declared element.
std::size_t scalar_bytes(int32_t type) {
    return type == FLUIDRAY_TYPE_FLOAT32 || type == FLUIDRAY_TYPE_INT32 ? 4 : 8;
}

// One array of the frame and the buffer behind it.
struct Array {
    fluidray_array view{nullptr, FLUIDRAY_TYPE_FLOAT32, 0, 0};
    std::unique_ptr<uint8_t[]> storage;
};

// Value of one scalar: a small coordinate-like number most of the time, edge cases otherwise.
double float_value(Bytes& in) {
    static const double special[] = {0.0, 1.0, -1.0, 0.05, 1e-3, 1e7, -1e7, 1e30, 1e-310,
                                     3.4e38, 1e300, k_inf, -k_inf, k_nan, -0.0};
    const uint8_t b = in.u8();
    if (b < 200) return (static_cast<double>(b) - 100.0) / 64.0; // -1.56 .. 1.55
    return special[b % (sizeof special / sizeof special[0])];
}

int64_t int_value(Bytes& in, int64_t n) {
    static const int64_t special[] = {-1, i64_min, i64_max, INT32_MAX, INT32_MIN, 1 << 20};
    const uint8_t b = in.u8();
    if (b < 200) return b % (n + 3); // mostly in range, sometimes just past it
    return special[b % (sizeof special / sizeof special[0])];
}

// Decodes one optional array of `n` elements whose slot wants `slot_components` scalars
// (0: any, attributes). The buffer holds exactly what the declared layout addresses.
void decode_array(Bytes& in, Array& a, int64_t n, int32_t slot_components, bool integers) {
    const uint8_t flags = in.u8();
    if ((flags & 3) == 0) return; // absent
    static const int32_t bad_types[] = {-1, 4, 100, INT32_MIN};
    const int32_t valid[] = {integers ? FLUIDRAY_TYPE_INT32 : FLUIDRAY_TYPE_FLOAT32,
                             integers ? FLUIDRAY_TYPE_INT64 : FLUIDRAY_TYPE_FLOAT64};
    a.view.type = (flags & 4) ? in.pick(bad_types) : valid[(flags >> 3) & 1];
    if (flags & 16) a.view.type = static_cast<int32_t>(in.u8() % 4); // a mismatched valid type
    static const int32_t comps[] = {0, 1, 2, 3, 4, 5, -1, 1000, INT32_MIN};
    a.view.components = (flags & 32) ? in.pick(comps) : (slot_components ? 0 : 1 + in.u8() % 4);
    const int32_t declared = a.view.components != 0 ? a.view.components : slot_components;
    // What one element occupies if the library honoured the declared components (capped: a
    // library that reads 1000 components of a rejected array overruns the buffer, as it should).
    const int64_t element =
        static_cast<int64_t>(scalar_bytes(a.view.type)) * std::clamp<int32_t>(declared, 1, 16);
    const int64_t strides[] = {0, element, element + 1 + in.u8() % 15, element - 1, -element, 1,
                               int64_t(1) << 62};
    a.view.stride = (flags & 64) ? strides[in.u8() % (sizeof strides / sizeof strides[0])] : 0;
    if (a.view.stride == int64_t(1) << 62 && n > 1) a.view.stride = element; // not addressable
    const int64_t step = std::max<int64_t>({a.view.stride, -a.view.stride, element});
    const std::size_t bytes = n > 0 ? static_cast<std::size_t>((n - 1) * step + element) : 1;
    a.storage = std::make_unique<uint8_t[]>(bytes);
    std::memset(a.storage.get(), 0, bytes);
    // The values as typed by the declared type, element by element.
    const std::size_t scalar = scalar_bytes(a.view.type);
    for (std::size_t off = 0; off + scalar <= bytes; off += scalar) {
        uint8_t* p = a.storage.get() + off;
        switch (a.view.type) {
        case FLUIDRAY_TYPE_FLOAT32: {
            const double d = float_value(in);
            const float f = std::isfinite(d) && std::abs(d) > 3.4e38 ? static_cast<float>(k_inf)
                                                                     : static_cast<float>(d);
            std::memcpy(p, &f, 4);
            break;
        }
        case FLUIDRAY_TYPE_INT32: {
            const int32_t v = static_cast<int32_t>(int_value(in, n));
            std::memcpy(p, &v, 4);
            break;
        }
        case FLUIDRAY_TYPE_INT64: {
            const int64_t v = int_value(in, n);
            std::memcpy(p, &v, 8);
            break;
        }
        default: {
            const double d = float_value(in);
            std::memcpy(p, &d, 8);
        }
        }
    }
    a.view.data = (flags & 128) && n > 0 && (flags & 3) == 3 ? nullptr : a.storage.get();
}

// How many neighbour indices a caller must back: the last offset when the offsets can pass
// (start at 0, never decrease), else 0 (the library stops before reading any index); -1 when
// no real caller could back them (more than 4096 or not an integer), so the fuzzer leaves the
// indices out.
int64_t indices_needed(const Array& a, int64_t rows) {
    // Offsets the library must refuse (a bad type, components or stride) need no indices.
    const std::size_t s = scalar_bytes(a.view.type);
    if (a.view.data == nullptr || rows <= 0 || a.view.type < 0 || a.view.type > 3 ||
        a.view.components > 1 || a.view.components < 0 ||
        (a.view.stride != 0 && a.view.stride < static_cast<int64_t>(s)))
        return 0;
    const std::size_t step = a.view.stride > 0 ? static_cast<std::size_t>(a.view.stride) : s;
    double prev = 0.0;
    for (int64_t i = 0; i < rows; ++i) {
        const uint8_t* p = a.storage.get() + static_cast<std::size_t>(i) * step;
        double v = 0.0;
        if (a.view.type == FLUIDRAY_TYPE_FLOAT32) {
            float x;
            std::memcpy(&x, p, 4);
            v = x;
        } else if (a.view.type == FLUIDRAY_TYPE_FLOAT64) {
            std::memcpy(&v, p, 8);
        } else if (a.view.type == FLUIDRAY_TYPE_INT32) {
            int32_t x;
            std::memcpy(&x, p, 4);
            v = x;
        } else {
            int64_t x;
            std::memcpy(&x, p, 8);
            v = static_cast<double>(x);
        }
        if (!(v >= 0.0 && v <= 4096.0) || v != std::floor(v)) return -1;
        if ((i == 0 && v != 0.0) || v < prev) return 0;
        prev = v;
    }
    return static_cast<int64_t>(prev);
}

int64_t count(Bytes& in) {
    static const int64_t special[] = {-1, i64_min, i64_max, int64_t(1) << 40};
    const uint8_t b = in.u8();
    return b < 240 ? b % 10 : special[b % 4];
}

} // namespace

extern "C" int LLVMFuzzerInitialize(int*, char***) {
    verbose = std::getenv("FUZZ_FRAME_VERBOSE") != nullptr;
    render_some = std::getenv("FUZZ_FRAME_RENDER") != nullptr;
    fluidray_config config;
    if (fluidray_config_init(&config) != FLUIDRAY_SUCCESS) broken("config_init");
    config.width = width;
    config.height = height;
    config.threads = 1;
    config.keep_image = 1;
    config.write_images = 0;
    config.write_stats = 0;
    if (fluidray_context_create(&config, &ctx) != FLUIDRAY_SUCCESS)
        broken(std::string("context_create: ") + fluidray_get_last_error(nullptr));
    return 0;
}

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, std::size_t size) {
    Bytes in(data, size);
    // The frame sits at the start of FLUIDRAY_STRUCT_SIZE_MAX bytes, so that any struct_size
    // the library accepts addresses memory the caller owns (zeros past the struct, or not).
    std::vector<uint64_t> frame_storage((FLUIDRAY_STRUCT_SIZE_MAX + 64) / 8, 0);
    fluidray_frame& f = *new (frame_storage.data()) fluidray_frame;
    if (fluidray_frame_init(&f) != FLUIDRAY_SUCCESS) broken("frame_init");
    static const double reals[] = {0.1, 0.05, 0.0, -1.0, 1e-30, 1e30, k_inf, k_nan};
    f.step = static_cast<int64_t>(in.u8()) - 8;
    f.time = in.pick(reals);
    f.solver_step_s = in.pick(reals);
    f.owned_count = count(in);
    f.ghost_count = in.u8() % 4 == 0 ? count(in) : 0;
    f.constant_h = in.pick(reals);
    // Arrays are only as long as a sane count says; insane counts must be rejected unread.
    const bool sane = f.owned_count >= 0 && f.ghost_count >= 0 && f.owned_count < 64 &&
                      f.ghost_count < 64;
    const int64_t n = sane ? f.owned_count + f.ghost_count : 0;
    Array position, velocity, h, kind, offsets, indices;
    decode_array(in, position, n, 3, false);
    decode_array(in, velocity, n, 3, false);
    decode_array(in, h, n, 1, false);
    decode_array(in, kind, n, 1, true);
    const int64_t rows = sane ? f.owned_count + 1 : 0;
    decode_array(in, offsets, rows, 1, true);
    const int64_t needed = indices_needed(offsets, rows);
    decode_array(in, indices, std::max<int64_t>(needed, 0), 1, true);
    if (needed < 0) indices.view.data = nullptr;
    f.position = position.view;
    f.velocity = velocity.view;
    f.smoothing_length = h.view;
    f.kind = kind.view;
    f.neighbour_offsets = offsets.view;
    f.neighbour_indices = indices.view;

    static const char* names[] = {"speed", "SPEED", "", "pressure", nullptr};
    const uint8_t na = in.u8();
    std::vector<Array> attr_arrays(na % 4);
    std::vector<fluidray_attribute> attributes(attr_arrays.size());
    for (std::size_t k = 0; k < attributes.size(); ++k) {
        decode_array(in, attr_arrays[k], n, 0, false);
        attributes[k].name = in.pick(names);
        attributes[k].array = attr_arrays[k].view;
    }
    f.attributes = attributes.empty() ? nullptr : attributes.data();
    f.attribute_count = static_cast<int64_t>(attributes.size());
    if (na & 4) f.attribute_count = (na & 8) ? -1 : i64_max; // a count the array does not back
    if (na & 16) f.attributes = nullptr;

    // Colour by a name that may or may not be among the attributes.
    const uint8_t c = in.u8();
    if (c & 1)
        fluidray_set_color_map(ctx, in.pick(names), FLUIDRAY_COLORMAP_VIRIDIS, 0, 1, (c >> 1) & 1);
    fluidray_set_mode(ctx, static_cast<fluidray_mode>(in.u8() % 4));

    // Last, so that the seeds keep the size init set: a struct_size from an older, a newer
    // or no header at all, and a newer caller's non-zero tail.
    const uint8_t z = in.u8();
    if (z >= 200) {
        const uint32_t own = static_cast<uint32_t>(sizeof(fluidray_frame));
        static const uint32_t sizes[] = {0, 4, own - 8, own + 8, own + 8, FLUIDRAY_STRUCT_SIZE_MAX,
                                         FLUIDRAY_STRUCT_SIZE_MAX + 1, UINT32_MAX};
        f.struct_size = sizes[z % 8];
        if (z % 8 == 4) reinterpret_cast<unsigned char*>(&f)[own + 3] = 1;
    }

    // A render of these frames costs about 150 ms in this build (ASan, UBSan, coverage) and a
    // check microseconds, so by default only the checks run (nothing kept or written: the
    // engine validates and returns); FUZZ_FRAME_RENDER=1 renders the frames whose byte here
    // is 1..32 (one in eight, and the seeds) into the kept image.
    const uint8_t r = in.u8();
    const bool render = render_some && r >= 1 && r <= 32;
    fluidray_set_keep_image(ctx, render ? 1 : 0);

    fluidray_get_last_error(ctx); // the last error stays until read: start clean
    const fluidray_status st = fluidray_execute(ctx, &f);
    const char* message = fluidray_get_last_error(ctx);
    if (message == nullptr) broken("get_last_error returned NULL");
    if (verbose) std::fprintf(stderr, "%s %s\n", fluidray_status_string(st), message);
    if (st != FLUIDRAY_SUCCESS && message[0] == '\0')
        broken(std::string("status ") + fluidray_status_string(st) + " without a message");
    if (st == FLUIDRAY_SUCCESS && message[0] != '\0')
        broken(std::string("success with a message: ") + message);
    if (st == FLUIDRAY_SUCCESS && render) {
        const uint8_t* rgba = nullptr;
        int32_t w = 0, hh = 0;
        if (fluidray_get_image(ctx, &rgba, &w, &hh) != FLUIDRAY_SUCCESS || rgba == nullptr ||
            w != width || hh != height)
            broken("success without the kept image");
    }
    if (c & 1) fluidray_set_color_map(ctx, nullptr, FLUIDRAY_COLORMAP_VIRIDIS, 0, 1, 1);
    return 0;
}
