// Misuse of the C ABI: every null, negative, NaN or inconsistent argument returns a status and a
// message naming the argument, never a crash, and the next valid call succeeds. Built against
// libfluidray and against libfluidray_stub (FLUIDRAY_TEST_STUB).
#include "fluidray/fluidray.h"
#include "particles.h"
#include <algorithm>
#include <catch2/catch.hpp>
#include <cmath>
#include <cstring>
#include <functional>
#include <limits>
#include <string>
#include <vector>

namespace {

// The enum parameters as a C caller passes them: any int. (In C++ an out-of-range enum value
// is itself undefined, so the calls go through the ABI-identical int signature.)
fluidray_status set_mode_int(fluidray_context ctx, int32_t mode) {
    using Fn = fluidray_status (*)(fluidray_context, int32_t);
    return reinterpret_cast<Fn>(&fluidray_set_mode)(ctx, mode);
}
fluidray_status set_color_map_int(fluidray_context ctx, const char* name, int32_t map, double lo,
                                  double hi, int32_t automatic) {
    using Fn = fluidray_status (*)(fluidray_context, const char*, int32_t, double, double, int32_t);
    return reinterpret_cast<Fn>(&fluidray_set_color_map)(ctx, name, map, lo, hi, automatic);
}

// A context without MPI and without output, and a valid frame of a small block.
struct Fixture {
    fluidray_context ctx = nullptr;
    std::vector<test_particle> particles = std::vector<test_particle>(8 * 8 * 8);
    fluidray_attribute pressure{};
    fluidray_frame frame{};
    int64_t n = 0;

    Fixture() {
        fluidray_config config;
        REQUIRE(fluidray_config_init(&config) == FLUIDRAY_SUCCESS);
        config.width = 32;
        config.height = 24;
        REQUIRE(fluidray_context_create(&config, &ctx) == FLUIDRAY_SUCCESS);
        n = test_block(particles.data(), 8, 8, 8, 1.0);
        reset();
    }
    ~Fixture() { fluidray_context_destroy(ctx); }
    void reset() { test_frame(&frame, particles.data(), n, &pressure, 1); }
    std::string error() { return fluidray_get_last_error(ctx); }
    // The frame must fail with `status` and a message containing `needle`; then, with the
    // frame restored, the next call must succeed.
    void expect_failure(
        fluidray_status status, const std::string& needle,
        const std::function<void()>& restore = [] {}) {
        const fluidray_status got = fluidray_execute(ctx, &frame);
        const std::string message = error();
        INFO("message: " << message);
        CHECK(got == status);
        CHECK(message.find(needle) != std::string::npos);
        CHECK(message.find("fluidray_execute") != std::string::npos);
        restore();
        reset();
        CHECK(fluidray_execute(ctx, &frame) == FLUIDRAY_SUCCESS);
        CHECK(error().empty());
    }
};

} // namespace

TEST_CASE("null context is rejected by every call, with a message", "[abi][misuse]") {
    fluidray_frame frame;
    fluidray_frame_init(&frame);
    fluidray_info info;
    const uint8_t* rgba = nullptr;
    int32_t w = 0, h = 0;
    const double v[3] = {0, 0, 0};
    fluidray_command command;
    const char* endpoint = nullptr;
    double width = 0.0;
    const fluidray_status statuses[] = {
        fluidray_context_destroy(nullptr),
        fluidray_execute(nullptr, &frame),
        fluidray_render_again(nullptr),
        fluidray_get_image(nullptr, &rgba, &w, &h),
        fluidray_write_image(nullptr, "x.png"),
        fluidray_get_info(nullptr, &info),
        fluidray_set_camera(nullptr, v, v, v, 45.0),
        fluidray_set_camera_auto(nullptr),
        fluidray_set_mode(nullptr, FLUIDRAY_MODE_AO),
        fluidray_set_image_size(nullptr, 10, 10),
        fluidray_set_color_map(nullptr, "a", FLUIDRAY_COLORMAP_VIRIDIS, 0, 1, 1),
        fluidray_set_keep_image(nullptr, 1),
        fluidray_set_output(nullptr, "d", 1, 1),
        fluidray_clear_triangles(nullptr),
        fluidray_wait(nullptr),
        fluidray_next_command(nullptr, &command),
        fluidray_declare_parameter(nullptr, "dt", 0, 1, 0.5, nullptr),
        fluidray_get_server_endpoint(nullptr, &endpoint),
        fluidray_ghost_width_needed(nullptr, 1.0, &width),
        fluidray_set_error_callback(nullptr, nullptr, nullptr),
    };
    for (fluidray_status s : statuses)
        CHECK(s == FLUIDRAY_ERROR_INVALID_ARGUMENT);
    const std::string message = fluidray_get_last_error(nullptr);
    CHECK(message == "fluidray_set_error_callback: ctx is NULL");
    CHECK(std::string(fluidray_get_last_error(nullptr)).empty()); // read clears
}

TEST_CASE("creation checks config and out, naming the field", "[abi][misuse]") {
    fluidray_context ctx = reinterpret_cast<fluidray_context>(1);
    CHECK(fluidray_context_create(nullptr, &ctx) == FLUIDRAY_ERROR_INVALID_ARGUMENT);
    CHECK(ctx == nullptr);
    CHECK(std::string(fluidray_get_last_error(nullptr)).find("config is NULL") !=
          std::string::npos);
    fluidray_config config;
    REQUIRE(fluidray_config_init(&config) == FLUIDRAY_SUCCESS);
    CHECK(fluidray_context_create(&config, nullptr) == FLUIDRAY_ERROR_INVALID_ARGUMENT);
    CHECK(std::string(fluidray_get_last_error(nullptr)).find("out is NULL") != std::string::npos);
    CHECK(fluidray_config_init(nullptr) == FLUIDRAY_ERROR_INVALID_ARGUMENT);
    CHECK(fluidray_frame_init(nullptr) == FLUIDRAY_ERROR_INVALID_ARGUMENT);

    struct Case {
        const char* field;
        void (*spoil)(fluidray_config&);
    };
    const Case cases[] = {
        {"config->width", [](fluidray_config& c) { c.width = 0; }},
        {"config->height", [](fluidray_config& c) { c.height = -5; }},
        {"config->mode", [](fluidray_config& c) { c.mode = 9; }},
        {"config->colormap", [](fluidray_config& c) { c.colormap = -1; }},
        {"config->every", [](fluidray_config& c) { c.every = 0; }},
        {"config->threads", [](fluidray_config& c) { c.threads = -2; }},
        {"config->comm", [](fluidray_config& c) { c.comm = -7; }},
        {"config->write_images", [](fluidray_config& c) { c.write_images = 2; }},
        {"config->fov_deg", [](fluidray_config& c) { c.fov_deg = 180.0; }},
        {"config->eye",
         [](fluidray_config& c) {
             c.camera_auto = 0;
             c.eye[1] = std::numeric_limits<double>::quiet_NaN();
         }},
        {"config->range_min",
         [](fluidray_config& c) {
             c.auto_range = 0;
             c.range_min = 2.0;
         }},
        {"config->distribution", [](fluidray_config& c) { c.distribution = 3; }},
        {"config->struct_size is 0", [](fluidray_config& c) { c.struct_size = 0; }},
        {"config->struct_size is 160", [](fluidray_config& c) { c.struct_size = 160; }},
        {"config->serve_endpoint", [](fluidray_config& c) { c.serve_endpoint = "udp://x:1"; }},
        {"config->serve_allow_remote", [](fluidray_config& c) { c.serve_allow_remote = -1; }},
        {"config->serve_max_clients", [](fluidray_config& c) { c.serve_max_clients = 1025; }},
        {"config->serve_secret_key_file",
         [](fluidray_config& c) { c.serve_secret_key_file = "k"; }},
        {"config->serve_heartbeat_s", [](fluidray_config& c) { c.serve_heartbeat_s = 61; }},
        {"config->serve_timeout_s", [](fluidray_config& c) { c.serve_timeout_s = 0.5; }},
        {"config->async", [](fluidray_config& c) { c.async = 2; }},
        {"config->reduced_scale", [](fluidray_config& c) { c.reduced_scale = 9; }},
        {"config->tolerance", [](fluidray_config& c) { c.tolerance = -1; }},
    };
    for (const Case& k : cases) {
        fluidray_config c;
        fluidray_config_init(&c);
        k.spoil(c);
        fluidray_context bad = nullptr;
        CHECK(fluidray_context_create(&c, &bad) == FLUIDRAY_ERROR_INVALID_ARGUMENT);
        CHECK(bad == nullptr);
        const std::string message = fluidray_get_last_error(nullptr);
        INFO("field " << k.field << ", message: " << message);
        CHECK(message.find(k.field) != std::string::npos);
    }
    // And after all that, a valid creation works.
    fluidray_context good = nullptr;
    REQUIRE(fluidray_context_create(&config, &good) == FLUIDRAY_SUCCESS);
    CHECK(fluidray_context_destroy(good) == FLUIDRAY_SUCCESS);
}

TEST_CASE("bad frames return a status naming the argument; the next call works", "[abi][misuse]") {
    Fixture f;
    REQUIRE(fluidray_execute(f.ctx, &f.frame) == FLUIDRAY_SUCCESS);

    SECTION("null frame") {
        CHECK(fluidray_execute(f.ctx, nullptr) == FLUIDRAY_ERROR_INVALID_ARGUMENT);
        CHECK(f.error() == "fluidray_execute: frame is NULL");
        CHECK(fluidray_execute(f.ctx, &f.frame) == FLUIDRAY_SUCCESS);
    }
    SECTION("null arrays with non-zero counts") {
        f.frame.position.data = nullptr;
        f.expect_failure(FLUIDRAY_ERROR_INVALID_ARGUMENT, "frame->position.data is NULL");
        f.frame.attributes = nullptr;
        f.expect_failure(FLUIDRAY_ERROR_INVALID_ARGUMENT, "frame->attributes is NULL");
        f.frame.smoothing_length.data = nullptr;
        f.expect_failure(FLUIDRAY_ERROR_INVALID_ARGUMENT, "frame->constant_h");
        f.pressure.array.data = nullptr;
        f.expect_failure(FLUIDRAY_ERROR_INVALID_ARGUMENT, "frame->attributes[0].array");
        f.pressure.name = nullptr;
        f.expect_failure(FLUIDRAY_ERROR_INVALID_ARGUMENT, "frame->attributes[0].name");
    }
    SECTION("negative counts") {
        f.frame.owned_count = -1;
        f.expect_failure(FLUIDRAY_ERROR_INVALID_ARGUMENT, "frame->owned_count");
        f.frame.ghost_count = -3;
        f.expect_failure(FLUIDRAY_ERROR_INVALID_ARGUMENT, "frame->ghost_count");
        f.frame.attribute_count = -1;
        f.expect_failure(FLUIDRAY_ERROR_INVALID_ARGUMENT, "frame->attribute_count");
        f.frame.owned_count = std::numeric_limits<int64_t>::max();
        f.expect_failure(FLUIDRAY_ERROR_INVALID_ARGUMENT, "frame->owned_count");
    }
    SECTION("NaN and infinite data") {
        test_particle& p7 = f.particles[7];
        test_particle& p3 = f.particles[3];
        test_particle& p4 = f.particles[4];
        const test_particle s7 = p7, s3 = p3, s4 = p4;
        p7.x[2] = std::numeric_limits<float>::quiet_NaN();
        f.expect_failure(FLUIDRAY_ERROR_INVALID_ARGUMENT,
                         "frame->position has a non-finite value at index 7", [&] { p7 = s7; });
        p3.v[0] = std::numeric_limits<float>::infinity();
        f.expect_failure(FLUIDRAY_ERROR_INVALID_ARGUMENT, "frame->velocity", [&] { p3 = s3; });
        p4.h = std::numeric_limits<double>::quiet_NaN();
        f.expect_failure(FLUIDRAY_ERROR_INVALID_ARGUMENT, "frame->smoothing_length",
                         [&] { p4 = s4; });
        p4.h = -1.0;
        f.expect_failure(FLUIDRAY_ERROR_INVALID_ARGUMENT, "frame->smoothing_length",
                         [&] { p4 = s4; });
        f.frame.time = std::numeric_limits<double>::quiet_NaN();
        f.expect_failure(FLUIDRAY_ERROR_INVALID_ARGUMENT, "frame->time");
    }
    SECTION("mismatched strides, types and components") {
        f.frame.position.stride = 8; // smaller than 3 x float32
        f.expect_failure(FLUIDRAY_ERROR_INVALID_ARGUMENT, "frame->position.stride is 8 bytes");
        f.frame.velocity.stride = -12;
        f.expect_failure(FLUIDRAY_ERROR_INVALID_ARGUMENT, "frame->velocity.stride");
        f.frame.smoothing_length.stride = 36; // not a multiple of 8
        f.expect_failure(FLUIDRAY_ERROR_INVALID_ARGUMENT, "frame->smoothing_length.stride");
        f.frame.position.type = 17;
        f.expect_failure(FLUIDRAY_ERROR_INVALID_ARGUMENT, "frame->position.type");
        f.frame.position.type = FLUIDRAY_TYPE_INT32;
        f.expect_failure(FLUIDRAY_ERROR_INVALID_ARGUMENT, "frame->position.type");
        f.frame.kind.type = FLUIDRAY_TYPE_FLOAT32;
        f.expect_failure(FLUIDRAY_ERROR_INVALID_ARGUMENT, "frame->kind.type");
        f.frame.velocity.components = 2;
        f.expect_failure(FLUIDRAY_ERROR_INVALID_ARGUMENT, "frame->velocity.components");
        f.pressure.array.components = 5;
        f.expect_failure(FLUIDRAY_ERROR_INVALID_ARGUMENT, "frame->attributes[0].array");
        f.frame.position.data = reinterpret_cast<const char*>(f.particles[0].x) + 1;
        f.expect_failure(FLUIDRAY_ERROR_INVALID_ARGUMENT, "frame->position.data is not aligned");
    }
    SECTION("kind codes and neighbour lists") {
        const int32_t k9 = f.particles[9].kind;
        f.particles[9].kind = 7;
        f.expect_failure(FLUIDRAY_ERROR_INVALID_ARGUMENT, "frame->kind",
                         [&] { f.particles[9].kind = k9; });
        std::vector<int32_t> offsets(static_cast<std::size_t>(f.n) + 1, 0);
        std::vector<int32_t> indices(1, 0);
        f.frame.neighbour_offsets = {offsets.data(), FLUIDRAY_TYPE_INT32, 1, 0};
        f.expect_failure(FLUIDRAY_ERROR_INVALID_ARGUMENT, "frame->neighbour_indices");
        offsets.back() = 1;
        indices[0] = static_cast<int32_t>(f.n) + 5; // beyond owned + ghosts
        f.frame.neighbour_offsets = {offsets.data(), FLUIDRAY_TYPE_INT32, 1, 0};
        f.frame.neighbour_indices = {indices.data(), FLUIDRAY_TYPE_INT32, 1, 0};
        f.expect_failure(FLUIDRAY_ERROR_INVALID_ARGUMENT, "frame->neighbour_indices");
        offsets[3] = 9; // decreasing offsets
        f.frame.neighbour_offsets = {offsets.data(), FLUIDRAY_TYPE_INT32, 1, 0};
        f.frame.neighbour_indices = {indices.data(), FLUIDRAY_TYPE_INT32, 1, 0};
        f.expect_failure(FLUIDRAY_ERROR_INVALID_ARGUMENT, "frame->neighbour_offsets");
    }
}

TEST_CASE("setters check their arguments", "[abi][misuse]") {
    Fixture f;
    const double eye[3] = {0, 0, 5}, target[3] = {0, 0, 0}, up[3] = {0, 1, 0};
    const double nan3[3] = {std::nan(""), 0, 0};
    CHECK(fluidray_set_camera(f.ctx, nullptr, target, up, 45) == FLUIDRAY_ERROR_INVALID_ARGUMENT);
    CHECK(f.error() == "fluidray_set_camera: eye is NULL");
    CHECK(fluidray_set_camera(f.ctx, eye, nan3, up, 45) == FLUIDRAY_ERROR_INVALID_ARGUMENT);
    CHECK(f.error().find("target") != std::string::npos);
    const double along[3] = {0, 0, -2};
    CHECK(fluidray_set_camera(f.ctx, eye, target, along, 45) == FLUIDRAY_ERROR_INVALID_ARGUMENT);
    CHECK(f.error().find("up") != std::string::npos);
    CHECK(fluidray_set_camera(f.ctx, eye, eye, up, 45) == FLUIDRAY_ERROR_INVALID_ARGUMENT);
    CHECK(fluidray_set_camera(f.ctx, eye, target, up, 0) == FLUIDRAY_ERROR_INVALID_ARGUMENT);
    CHECK(f.error().find("fov_deg") != std::string::npos);
    CHECK(fluidray_set_camera(f.ctx, eye, target, up, 45) == FLUIDRAY_SUCCESS);
    CHECK(set_mode_int(f.ctx, 4) == FLUIDRAY_ERROR_INVALID_ARGUMENT);
    CHECK(f.error().find("mode") != std::string::npos);
    CHECK(fluidray_set_image_size(f.ctx, 0, 10) == FLUIDRAY_ERROR_INVALID_ARGUMENT);
    CHECK(f.error().find("width") != std::string::npos);
    CHECK(fluidray_set_image_size(f.ctx, 10, 100000) == FLUIDRAY_ERROR_INVALID_ARGUMENT);
    CHECK(f.error().find("height") != std::string::npos);
    CHECK(set_color_map_int(f.ctx, "p", 3, 0, 1, 1) == FLUIDRAY_ERROR_INVALID_ARGUMENT);
    CHECK(f.error().find("colormap") != std::string::npos);
    CHECK(fluidray_set_color_map(f.ctx, "p", FLUIDRAY_COLORMAP_VIRIDIS, 1, 1, 0) ==
          FLUIDRAY_ERROR_INVALID_ARGUMENT);
    CHECK(f.error().find("range_min") != std::string::npos);
    CHECK(fluidray_set_keep_image(f.ctx, 3) == FLUIDRAY_ERROR_INVALID_ARGUMENT);
    CHECK(f.error().find("keep") != std::string::npos);
    CHECK(fluidray_set_output(f.ctx, nullptr, 5, 1) == FLUIDRAY_ERROR_INVALID_ARGUMENT);
    CHECK(f.error().find("write_images") != std::string::npos);
    CHECK(fluidray_write_image(f.ctx, nullptr) == FLUIDRAY_ERROR_INVALID_ARGUMENT);
    CHECK(f.error().find("path") != std::string::npos);
    CHECK(fluidray_get_info(f.ctx, nullptr) == FLUIDRAY_ERROR_INVALID_ARGUMENT);
    CHECK(f.error().find("info") != std::string::npos);
    const uint8_t* rgba = nullptr;
    int32_t w = 0;
    CHECK(fluidray_get_image(f.ctx, &rgba, &w, nullptr) == FLUIDRAY_ERROR_INVALID_ARGUMENT);
    CHECK(f.error().find("height") != std::string::npos);

    const float vertices[] = {0, 0, 0, 1, 0, 0, 0, 1, 0};
    const int32_t bad[] = {0, 1, 3};
    const int32_t good[] = {0, 1, 2};
    fluidray_array v = {vertices, FLUIDRAY_TYPE_FLOAT32, 3, 0};
    fluidray_array t = {bad, FLUIDRAY_TYPE_INT32, 3, 0};
    CHECK(fluidray_add_triangles(f.ctx, &v, 3, &t, 1, nullptr) == FLUIDRAY_ERROR_INVALID_ARGUMENT);
    CHECK(f.error().find("indices of triangle 0") != std::string::npos);
    CHECK(fluidray_add_triangles(f.ctx, nullptr, 3, &t, 1, nullptr) ==
          FLUIDRAY_ERROR_INVALID_ARGUMENT);
    CHECK(f.error().find("vertices") != std::string::npos);
    CHECK(fluidray_add_triangles(f.ctx, &v, -1, &t, 1, nullptr) == FLUIDRAY_ERROR_INVALID_ARGUMENT);
    CHECK(f.error().find("vertex_count") != std::string::npos);
    t.data = good;
    const float grey[3] = {0.5f, 0.5f, 0.5f};
    CHECK(fluidray_add_triangles(f.ctx, &v, 3, &t, 1, grey) == FLUIDRAY_SUCCESS);
    CHECK(fluidray_clear_triangles(f.ctx) == FLUIDRAY_SUCCESS);
    // Nothing broke: a frame still goes through.
    CHECK(fluidray_execute(f.ctx, &f.frame) == FLUIDRAY_SUCCESS);
}

TEST_CASE("the last error stays until read; the callback sees every error", "[abi][misuse]") {
    Fixture f;
    struct Seen {
        int calls = 0;
        fluidray_status status = FLUIDRAY_SUCCESS;
        std::string message;
    } seen;
    auto callback = [](void* user, fluidray_status status, const char* message) {
        Seen* s = static_cast<Seen*>(user);
        ++s->calls;
        s->status = status;
        s->message = message;
    };
    REQUIRE(fluidray_set_error_callback(f.ctx, callback, &seen) == FLUIDRAY_SUCCESS);
    CHECK(set_mode_int(f.ctx, -1) == FLUIDRAY_ERROR_INVALID_ARGUMENT);
    CHECK(fluidray_execute(f.ctx, &f.frame) == FLUIDRAY_SUCCESS); // success keeps the message
    CHECK(fluidray_execute(f.ctx, nullptr) == FLUIDRAY_ERROR_INVALID_ARGUMENT);
    CHECK(seen.calls == 2);
    CHECK(seen.status == FLUIDRAY_ERROR_INVALID_ARGUMENT);
    CHECK(seen.message == "fluidray_execute: frame is NULL");
    CHECK(f.error() == "fluidray_execute: frame is NULL"); // the latest one
    CHECK(f.error().empty());
    REQUIRE(fluidray_set_error_callback(f.ctx, nullptr, nullptr) == FLUIDRAY_SUCCESS);
    CHECK(fluidray_execute(f.ctx, nullptr) == FLUIDRAY_ERROR_INVALID_ARGUMENT);
    CHECK(seen.calls == 2);
}

TEST_CASE("calls after destroy are rejected; destroy then create works", "[abi][misuse]") {
    fluidray_config config;
    fluidray_config_init(&config);
    for (int round = 0; round < 3; ++round) {
        fluidray_context ctx = nullptr;
        REQUIRE(fluidray_context_create(&config, &ctx) == FLUIDRAY_SUCCESS);
        std::vector<test_particle> p(5 * 5 * 5);
        fluidray_attribute a;
        fluidray_frame frame;
        test_frame(&frame, p.data(), test_block(p.data(), 5, 5, 5, 1.0), &a, 0);
        CHECK(fluidray_execute(ctx, &frame) == FLUIDRAY_SUCCESS);
        REQUIRE(fluidray_context_destroy(ctx) == FLUIDRAY_SUCCESS);
        // The handle is dead now; the registry rejects it instead of touching freed memory.
        fluidray_context dead = ctx;
        CHECK(fluidray_execute(dead, &frame) == FLUIDRAY_ERROR_INVALID_ARGUMENT);
        CHECK(std::string(fluidray_get_last_error(dead)).find("not a live context") !=
              std::string::npos);
        CHECK(fluidray_context_destroy(dead) == FLUIDRAY_ERROR_INVALID_ARGUMENT);
    }
}

TEST_CASE("nothing to render yet is an invalid operation", "[abi][misuse]") {
    Fixture f;
    const uint8_t* rgba = reinterpret_cast<const uint8_t*>(1);
    int32_t w = -1, h = -1;
#ifdef FLUIDRAY_TEST_STUB
    CHECK(fluidray_render_again(f.ctx) == FLUIDRAY_ERROR_INVALID_OPERATION);
    CHECK(fluidray_get_image(f.ctx, &rgba, &w, &h) == FLUIDRAY_ERROR_UNSUPPORTED);
#else
    CHECK(fluidray_render_again(f.ctx) == FLUIDRAY_ERROR_INVALID_OPERATION);
    CHECK(f.error().find("no model") != std::string::npos);
    CHECK(fluidray_get_image(f.ctx, &rgba, &w, &h) == FLUIDRAY_ERROR_INVALID_OPERATION);
    CHECK(rgba == nullptr);
    CHECK(w == 0);
    // Without output and keep_image nothing is rendered, so still nothing to show.
    CHECK(fluidray_execute(f.ctx, &f.frame) == FLUIDRAY_SUCCESS);
    fluidray_info info;
    REQUIRE(fluidray_get_info(f.ctx, &info) == FLUIDRAY_SUCCESS);
    CHECK(info.frames_processed == 1);
    CHECK(info.frames_rendered == 0);
    CHECK(fluidray_render_again(f.ctx) == FLUIDRAY_ERROR_INVALID_OPERATION);
#endif
}

#ifndef FLUIDRAY_TEST_STUB
TEST_CASE("a failing frame between good ones leaves the context working", "[abi][misuse]") {
    Fixture f;
    REQUIRE(fluidray_set_keep_image(f.ctx, 1) == FLUIDRAY_SUCCESS);
    REQUIRE(fluidray_set_color_map(f.ctx, "pressure", FLUIDRAY_COLORMAP_VIRIDIS, 0, 1, 1) ==
            FLUIDRAY_SUCCESS);
    REQUIRE(fluidray_execute(f.ctx, &f.frame) == FLUIDRAY_SUCCESS);
    const uint8_t* rgba = nullptr;
    int32_t w = 0, h = 0;
    REQUIRE(fluidray_get_image(f.ctx, &rgba, &w, &h) == FLUIDRAY_SUCCESS);
    CHECK(w == 32);
    CHECK(h == 24);
    const std::vector<uint8_t> first(rgba, rgba + 4 * w * h);
    // An unknown colour attribute fails the frame, naming it.
    REQUIRE(fluidray_set_color_map(f.ctx, "vorticity", FLUIDRAY_COLORMAP_VIRIDIS, 0, 1, 1) ==
            FLUIDRAY_SUCCESS);
    CHECK(fluidray_execute(f.ctx, &f.frame) == FLUIDRAY_ERROR_INVALID_ARGUMENT);
    CHECK(f.error().find("'vorticity'") != std::string::npos);
    // The next good frame renders the same image as the first.
    REQUIRE(fluidray_set_color_map(f.ctx, "pressure", FLUIDRAY_COLORMAP_VIRIDIS, 0, 1, 1) ==
            FLUIDRAY_SUCCESS);
    f.reset();
    REQUIRE(fluidray_execute(f.ctx, &f.frame) == FLUIDRAY_SUCCESS);
    REQUIRE(fluidray_get_image(f.ctx, &rgba, &w, &h) == FLUIDRAY_SUCCESS);
    CHECK(std::vector<uint8_t>(rgba, rgba + 4 * w * h) == first);
}
#endif

// A caller's struct with room for fields a newer header would add after the known ones.
template <class T> struct Grown {
    T known;
    uint64_t newer[2];
};

TEST_CASE("struct_size: init sets it, garbage is refused, a newer struct's zero tail is fine",
          "[abi][misuse][struct_size]") {
    Fixture f;
    std::string message;
    auto fails = [&](fluidray_status s) {
        message = f.error();
        return s == FLUIDRAY_ERROR_INVALID_ARGUMENT;
    };
    SECTION("frame") {
        for (uint32_t bad : {0u, 8u, 208u, 217u, 1032u, 0xabababab}) {
            f.frame.struct_size = bad;
            CHECK(fails(fluidray_execute(f.ctx, &f.frame)));
            INFO("struct_size " << bad << ": " << message);
            CHECK(message.find("fluidray_execute: frame->struct_size is " + std::to_string(bad)) ==
                  0);
            CHECK(message.find("fluidray_frame_init") != std::string::npos);
        }
        f.reset();
        // A newer header's frame: its unknown fields at 0 mean their defaults.
        Grown<fluidray_frame> g;
        std::memset(&g, 0xcd, sizeof g);
        REQUIRE(fluidray_frame_init_sized(&g.known, sizeof g) == FLUIDRAY_SUCCESS);
        CHECK(g.known.struct_size == sizeof g);
        CHECK(g.newer[0] == 0);
        CHECK(g.newer[1] == 0);
        CHECK(g.known.solver_step_s == -1.0);
        const uint32_t size = g.known.struct_size;
        g.known = f.frame;
        g.known.struct_size = size;
        CHECK(fluidray_execute(f.ctx, &g.known) == FLUIDRAY_SUCCESS);
        g.newer[1] = 1;
        CHECK(fails(fluidray_execute(f.ctx, &g.known)));
        CHECK(message.find("newer fields must stay 0") != std::string::npos);
        // init refuses sizes it cannot fill and writes nothing then.
        fluidray_frame untouched;
        std::memset(&untouched, 0x5a, sizeof untouched);
        CHECK(fluidray_frame_init_sized(&untouched, 100) == FLUIDRAY_ERROR_INVALID_ARGUMENT);
        CHECK(untouched.struct_size == 0x5a5a5a5a);
        f.frame.reserved = 3;
        f.expect_failure(FLUIDRAY_ERROR_INVALID_ARGUMENT, "frame->reserved is 3, must be 0");
    }
    SECTION("config and info") {
        Grown<fluidray_config> g;
        REQUIRE(fluidray_config_init_sized(&g.known, sizeof g) == FLUIDRAY_SUCCESS);
        CHECK(g.known.width == 1920);
        fluidray_context ctx = nullptr;
        CHECK(fluidray_context_create(&g.known, &ctx) == FLUIDRAY_SUCCESS);
        Grown<fluidray_info> info;
        std::memset(&info, 0xee, sizeof info);
        REQUIRE(fluidray_get_info_sized(ctx, &info.known, sizeof info) == FLUIDRAY_SUCCESS);
        CHECK(info.known.struct_size == sizeof info);
        CHECK(info.known.last_step == -1);
        CHECK(info.newer[0] == 0);
        CHECK(fluidray_get_info_sized(ctx, &info.known, 64) == FLUIDRAY_ERROR_INVALID_ARGUMENT);
        CHECK(std::string(fluidray_get_last_error(ctx)).find("struct_size is 64") !=
              std::string::npos);
        CHECK(fluidray_context_destroy(ctx) == FLUIDRAY_SUCCESS);
        g.newer[0] = 7;
        ctx = nullptr;
        CHECK(fluidray_context_create(&g.known, &ctx) == FLUIDRAY_ERROR_INVALID_ARGUMENT);
        CHECK(ctx == nullptr);
        CHECK(std::string(fluidray_get_last_error(nullptr)).find("config->struct_size") !=
              std::string::npos);
        CHECK(fluidray_config_init_sized(&g.known, 4) == FLUIDRAY_ERROR_INVALID_ARGUMENT);
    }
}

TEST_CASE("the distribution is a setting, checked like the others", "[abi][misuse]") {
    Fixture f;
    using Fn = fluidray_status (*)(fluidray_context, int32_t);
    const Fn set_int = reinterpret_cast<Fn>(&fluidray_set_distribution);
    CHECK(set_int(f.ctx, 3) == FLUIDRAY_ERROR_INVALID_ARGUMENT);
    CHECK(f.error() == "fluidray_set_distribution: distribution is 3, not a fluidray_distribution "
                       "(0 auto, 1 halo, 2 gather)");
    for (fluidray_distribution d :
         {FLUIDRAY_DISTRIBUTION_GATHER, FLUIDRAY_DISTRIBUTION_HALO, FLUIDRAY_DISTRIBUTION_AUTO}) {
        CHECK(fluidray_set_distribution(f.ctx, d) == FLUIDRAY_SUCCESS);
        CHECK(fluidray_execute(f.ctx, &f.frame) == FLUIDRAY_SUCCESS);
    }
}

TEST_CASE("fluidray_get_info says when the last frame failed", "[abi][misuse]") {
    Fixture f;
    fluidray_info info;
    REQUIRE(fluidray_execute(f.ctx, &f.frame) == FLUIDRAY_SUCCESS);
    REQUIRE(fluidray_get_info(f.ctx, &info) == FLUIDRAY_SUCCESS);
    CHECK(info.last_status == FLUIDRAY_SUCCESS);
    CHECK(info.frames_failed == 0);
    f.frame.step = 5;
    f.frame.owned_count = -1;
    CHECK(fluidray_execute(f.ctx, &f.frame) == FLUIDRAY_ERROR_INVALID_ARGUMENT);
    REQUIRE(fluidray_get_info(f.ctx, &info) == FLUIDRAY_SUCCESS);
    CHECK(info.last_status == FLUIDRAY_ERROR_INVALID_ARGUMENT);
    CHECK(info.frames_failed == 1);
    CHECK(info.last_step == 0); // the last successful frame's, not the failed one's
    CHECK(info.execute_calls == 1);
    f.reset();
    CHECK(fluidray_execute(f.ctx, &f.frame) == FLUIDRAY_SUCCESS);
    REQUIRE(fluidray_get_info(f.ctx, &info) == FLUIDRAY_SUCCESS);
    CHECK(info.last_status == FLUIDRAY_SUCCESS);
    CHECK(info.frames_failed == 1);
}

TEST_CASE("fluidray_get_info names the step and rank of the last failure",
          "[abi][misuse][issue9]") {
    Fixture f;
    fluidray_info info;
    REQUIRE(fluidray_get_info(f.ctx, &info) == FLUIDRAY_SUCCESS);
    CHECK(info.last_failed_step == -1);
    CHECK(info.last_failed_rank == -1);
    f.frame.step = 4;
    REQUIRE(fluidray_execute(f.ctx, &f.frame) == FLUIDRAY_SUCCESS);
    f.frame.step = 5;
    f.particles[2].h = -1.0;
    CHECK(fluidray_execute(f.ctx, &f.frame) == FLUIDRAY_ERROR_INVALID_ARGUMENT);
    f.particles[2].h = 1.0;
    REQUIRE(fluidray_get_info(f.ctx, &info) == FLUIDRAY_SUCCESS);
    CHECK(info.last_step == 4); // the last successful frame's
    CHECK(info.last_failed_step == 5);
    CHECK(info.last_failed_rank == 0);
    CHECK(info.reserved2 == 0);
    // A later success leaves the last failure as it was; a call without a frame has no step.
    f.frame.step = 6;
    REQUIRE(fluidray_execute(f.ctx, &f.frame) == FLUIDRAY_SUCCESS);
    REQUIRE(fluidray_get_info(f.ctx, &info) == FLUIDRAY_SUCCESS);
    CHECK(info.last_step == 6);
    CHECK(info.last_failed_step == 5);
    CHECK(fluidray_execute(f.ctx, nullptr) == FLUIDRAY_ERROR_INVALID_ARGUMENT);
    REQUIRE(fluidray_get_info(f.ctx, &info) == FLUIDRAY_SUCCESS);
    CHECK(info.last_failed_step == -1);
    CHECK(info.frames_failed == 2);
    // An API 0.3 info (160 bytes) gets none of it.
    std::memset(&info, 0xee, sizeof info);
    REQUIRE(fluidray_get_info_sized(f.ctx, &info, 160) == FLUIDRAY_SUCCESS);
    CHECK(info.last_failed_step == static_cast<int64_t>(0xeeeeeeeeeeeeeeeeULL));
}

TEST_CASE("fluidray_ghost_width_needed: a constant times h_max, h_max checked",
          "[abi][misuse][issue9]") {
    Fixture f;
    double width = -1.0;
    REQUIRE(fluidray_ghost_width_needed(f.ctx, 0.5, &width) == FLUIDRAY_SUCCESS);
    CHECK(width == 1.5); // 3 h_max, the halo fluidray builds itself
    REQUIRE(fluidray_ghost_width_needed(f.ctx, 1e-12, &width) == FLUIDRAY_SUCCESS);
    CHECK(width == 3e-12);
    CHECK(fluidray_ghost_width_needed(f.ctx, 1.0, nullptr) == FLUIDRAY_ERROR_INVALID_ARGUMENT);
    CHECK(f.error() == "fluidray_ghost_width_needed: width is NULL");
    for (double bad : {0.0, -1.0, 1e-13, 2e12, std::numeric_limits<double>::quiet_NaN(),
                       std::numeric_limits<double>::infinity()}) {
        width = -1.0;
        CHECK(fluidray_ghost_width_needed(f.ctx, bad, &width) == FLUIDRAY_ERROR_INVALID_ARGUMENT);
        CHECK(width == 0.0);
        const std::string message = f.error();
        INFO(message);
        CHECK(message.rfind("fluidray_ghost_width_needed: h_max is ", 0) == 0);
        CHECK(message.find("outside 1e-12..1e12 length units") != std::string::npos);
    }
    CHECK(f.error().empty());
    CHECK(fluidray_ghost_width_needed(f.ctx, 1e-13, &width) == FLUIDRAY_ERROR_INVALID_ARGUMENT);
    CHECK(f.error().rfind("fluidray_ghost_width_needed: h_max is 1e-13,", 0) == 0);
}

namespace {

// The fixture's last 16 particles as ghosts, with owners, indices and periodic flags.
struct Ghosts {
    std::vector<int32_t> owner = std::vector<int32_t>(16, 0);
    std::vector<int32_t> periodic = std::vector<int32_t>(16, 1);
    std::vector<int64_t> index = std::vector<int64_t>(16, 3);
    void apply(Fixture& f) {
        f.frame.owned_count = f.n - 16;
        f.frame.ghost_count = 16;
        f.frame.ghost_owner = {owner.data(), FLUIDRAY_TYPE_INT32, 1, 0};
        f.frame.ghost_owner_index = {index.data(), FLUIDRAY_TYPE_INT64, 1, 0};
        f.frame.ghost_periodic = {periodic.data(), FLUIDRAY_TYPE_INT32, 1, 0};
    }
};

// Full rows of the fixture's owned particles: every other particle within 1.25 h (h = 1).
void full_rows(const Fixture& f, std::vector<int32_t>& offsets, std::vector<int32_t>& indices) {
    offsets.assign(1, 0);
    indices.clear();
    for (int64_t i = 0; i < f.n; ++i) {
        for (int64_t j = 0; j < f.n; ++j) {
            float d2 = 0.0f;
            for (int c = 0; c < 3; ++c) {
                const float d = f.particles[i].x[c] - f.particles[j].x[c];
                d2 += d * d;
            }
            if (j != i && d2 <= 1.25f * 1.25f) indices.push_back(static_cast<int32_t>(j));
        }
        offsets.push_back(static_cast<int32_t>(indices.size()));
    }
}

} // namespace

TEST_CASE("the solver's ghosts and how its lists were built are checked, each message naming "
          "its field",
          "[abi][misuse][issue9]") {
    Fixture f;
    Ghosts g;
    // Periodic images of this rank's own particles (owner 0, flagged): accepted.
    g.apply(f);
    REQUIRE(fluidray_execute(f.ctx, &f.frame) == FLUIDRAY_SUCCESS);
    INFO(f.error());

    SECTION("shapes (adaptor)") {
        g.apply(f);
        f.frame.ghost_owner.type = FLUIDRAY_TYPE_FLOAT32;
        f.expect_failure(FLUIDRAY_ERROR_INVALID_ARGUMENT,
                         "frame->ghost_owner.type is float32, must be int32");
        g.apply(f);
        f.frame.ghost_owner_index.type = FLUIDRAY_TYPE_FLOAT64;
        f.expect_failure(FLUIDRAY_ERROR_INVALID_ARGUMENT,
                         "frame->ghost_owner_index.type is float64, must be int32 or int64");
        g.apply(f);
        f.frame.ghost_periodic.type = FLUIDRAY_TYPE_INT64;
        f.expect_failure(FLUIDRAY_ERROR_INVALID_ARGUMENT,
                         "frame->ghost_periodic.type is int64, must be int32");
        g.apply(f);
        f.frame.ghost_periodic.stride = 2;
        f.expect_failure(FLUIDRAY_ERROR_INVALID_ARGUMENT, "frame->ghost_periodic.stride is 2");
        g.apply(f);
        f.frame.ghost_owner.components = 3;
        f.expect_failure(FLUIDRAY_ERROR_INVALID_ARGUMENT, "frame->ghost_owner.components is 3");
        g.apply(f);
        f.frame.ghost_owner_index.data = nullptr;
        f.expect_failure(FLUIDRAY_ERROR_INVALID_ARGUMENT,
                         "frame->ghost_owner_index.data is NULL but frame->ghost_owner is given; "
                         "pass both or neither");
        g.apply(f);
        f.frame.ghost_owner.data = nullptr;
        f.expect_failure(FLUIDRAY_ERROR_INVALID_ARGUMENT,
                         "frame->ghost_owner.data is NULL but frame->ghost_owner_index is given");
        f.frame.ghost_width = -2.0;
        f.expect_failure(FLUIDRAY_ERROR_INVALID_ARGUMENT,
                         "frame->ghost_width is -2, must be finite and >= 0 (length units; 0 = "
                         "unknown)");
        f.frame.ghost_width = std::numeric_limits<double>::quiet_NaN();
        f.expect_failure(FLUIDRAY_ERROR_INVALID_ARGUMENT, "frame->ghost_width is nan");
        f.frame.neighbour_radius = std::numeric_limits<double>::infinity();
        f.expect_failure(FLUIDRAY_ERROR_INVALID_ARGUMENT,
                         "frame->neighbour_radius is inf, must be finite and >= 0 (units of h_i");
        f.frame.neighbour_half = 2;
        f.expect_failure(FLUIDRAY_ERROR_INVALID_ARGUMENT,
                         "frame->neighbour_half is 2, must be 0 or 1");
        f.frame.neighbour_self = -1;
        f.expect_failure(FLUIDRAY_ERROR_INVALID_ARGUMENT,
                         "frame->neighbour_self is -1, must be 0 or 1");
    }
    SECTION("data (validate)") {
        const std::string first = "ghost 0 (frame index " + std::to_string(f.n - 16) + ")";
        g.owner[0] = 1;
        g.apply(f);
        f.expect_failure(FLUIDRAY_ERROR_INVALID_ARGUMENT,
                         "frame->ghost_owner is rank 1 at " + first +
                             ", outside 0..0 (the communicator has 1 rank)",
                         [&] { g.owner[0] = 0; });
        g.periodic[3] = 0;
        g.apply(f);
        f.expect_failure(FLUIDRAY_ERROR_INVALID_ARGUMENT,
                         "is owned by this rank (0) but is not marked periodic",
                         [&] { g.periodic[3] = 1; });
        g.periodic[5] = 7;
        g.apply(f);
        f.expect_failure(FLUIDRAY_ERROR_INVALID_ARGUMENT, "frame->ghost_periodic is 7 at ghost 5",
                         [&] { g.periodic[5] = 1; });
        g.index[0] = -1;
        g.apply(f);
        f.expect_failure(FLUIDRAY_ERROR_INVALID_ARGUMENT,
                         "frame->ghost_owner_index is -1 at " + first, [&] { g.index[0] = 3; });
        // Flags alone (no owners) are fine; ghost arrays without ghosts are ignored.
        g.apply(f);
        f.frame.ghost_owner.data = f.frame.ghost_owner_index.data = nullptr;
        CHECK(fluidray_execute(f.ctx, &f.frame) == FLUIDRAY_SUCCESS);
        f.reset();
        f.frame.ghost_owner = {g.owner.data(), FLUIDRAY_TYPE_FLOAT32, 1, 0};
        CHECK(fluidray_execute(f.ctx, &f.frame) == FLUIDRAY_SUCCESS);
    }
    SECTION("lists built for too small a radius, half lists said or not") {
        std::vector<int32_t> offsets, indices;
        full_rows(f, offsets, indices);
        auto lists = [&] {
            f.frame.neighbour_offsets = {offsets.data(), FLUIDRAY_TYPE_INT32, 1, 0};
            f.frame.neighbour_indices = {indices.data(), FLUIDRAY_TYPE_INT32, 1, 0};
        };
        lists();
        f.frame.neighbour_radius = 1.25;
        REQUIRE(fluidray_execute(f.ctx, &f.frame) == FLUIDRAY_SUCCESS);
        lists();
        f.frame.neighbour_radius = 1.0;
        f.expect_failure(FLUIDRAY_ERROR_INVALID_ARGUMENT,
                         "the neighbour lists were built for 1 h, fluidray needs 1.25 h "
                         "(frame->neighbour_radius;");
        lists();
        f.frame.neighbour_half = 1;
        f.expect_failure(FLUIDRAY_ERROR_INVALID_ARGUMENT,
                         "list each other, but neighbour_half says each pair is in one of its "
                         "two rows only");
        // The half list itself: refused as a full list, accepted as what it is.
        std::vector<int32_t> half_offsets{0}, half;
        for (std::size_t i = 0; i + 1 < offsets.size(); ++i) {
            for (int32_t k = offsets[i]; k < offsets[i + 1]; ++k)
                if (static_cast<std::size_t>(indices[static_cast<std::size_t>(k)]) > i)
                    half.push_back(indices[static_cast<std::size_t>(k)]);
            half_offsets.push_back(static_cast<int32_t>(half.size()));
        }
        offsets = half_offsets;
        indices = half;
        lists();
        f.expect_failure(FLUIDRAY_ERROR_INVALID_ARGUMENT, "(a half list, each pair once?");
        lists();
        f.frame.neighbour_half = 1;
        CHECK(fluidray_execute(f.ctx, &f.frame) == FLUIDRAY_SUCCESS);
    }
}

#ifndef FLUIDRAY_TEST_STUB
namespace {

std::vector<uint8_t> current_image(fluidray_context ctx) {
    const uint8_t* rgba = nullptr;
    int32_t w = 0, h = 0;
    REQUIRE(fluidray_get_image(ctx, &rgba, &w, &h) == FLUIDRAY_SUCCESS);
    return std::vector<uint8_t>(rgba, rgba + 4 * w * h);
}

// Pixels whose RGBA differs from pixel 0 (the background in the corner).
int lit_pixels(const std::vector<uint8_t>& rgba) {
    int lit = 0;
    for (std::size_t i = 0; i < rgba.size(); i += 4)
        if (std::memcmp(&rgba[i], &rgba[0], 4) != 0) ++lit;
    return lit;
}

} // namespace

TEST_CASE("a half list and periodic images give the plain frame's image, byte for byte",
          "[abi][issue9]") {
    Fixture f;
    REQUIRE(fluidray_set_keep_image(f.ctx, 1) == FLUIDRAY_SUCCESS);
    std::vector<int32_t> offsets, indices, half_offsets{0}, half;
    full_rows(f, offsets, indices);
    for (std::size_t i = 0; i + 1 < offsets.size(); ++i) {
        for (int32_t k = offsets[i]; k < offsets[i + 1]; ++k)
            if (static_cast<std::size_t>(indices[static_cast<std::size_t>(k)]) > i)
                half.push_back(indices[static_cast<std::size_t>(k)]);
        half_offsets.push_back(static_cast<int32_t>(half.size()));
    }
    f.frame.neighbour_offsets = {offsets.data(), FLUIDRAY_TYPE_INT32, 1, 0};
    f.frame.neighbour_indices = {indices.data(), FLUIDRAY_TYPE_INT32, 1, 0};
    REQUIRE(fluidray_execute(f.ctx, &f.frame) == FLUIDRAY_SUCCESS);
    const std::vector<uint8_t> full_image = current_image(f.ctx);
    REQUIRE(lit_pixels(full_image) > 0);
    f.frame.neighbour_offsets = {half_offsets.data(), FLUIDRAY_TYPE_INT32, 1, 0};
    f.frame.neighbour_indices = {half.data(), FLUIDRAY_TYPE_INT32, 1, 0};
    f.frame.neighbour_half = 1;
    REQUIRE(fluidray_execute(f.ctx, &f.frame) == FLUIDRAY_SUCCESS);
    CHECK(current_image(f.ctx) == full_image);

    // The last 16 particles as periodic images of this rank's own: the image without them.
    f.reset();
    f.frame.owned_count = f.n - 16;
    REQUIRE(fluidray_execute(f.ctx, &f.frame) == FLUIDRAY_SUCCESS);
    const std::vector<uint8_t> without = current_image(f.ctx);
    Ghosts g;
    g.apply(f);
    REQUIRE(fluidray_execute(f.ctx, &f.frame) == FLUIDRAY_SUCCESS);
    CHECK(current_image(f.ctx) == without);
    // Not marked as images (and without owners) they are left out all the same: at one rank
    // every ghost is a copy of an owned particle (issue 19; before, they were neighbours).
    f.frame.ghost_periodic.data = f.frame.ghost_owner.data = f.frame.ghost_owner_index.data =
        nullptr;
    REQUIRE(fluidray_execute(f.ctx, &f.frame) == FLUIDRAY_SUCCESS);
    CHECK(current_image(f.ctx) == without);
}

TEST_CASE("set_camera_auto goes back to the configured automatic camera, byte for byte",
          "[abi][issue13]") {
    Fixture f;
    REQUIRE(fluidray_set_keep_image(f.ctx, 1) == FLUIDRAY_SUCCESS);
    REQUIRE(fluidray_execute(f.ctx, &f.frame) == FLUIDRAY_SUCCESS);
    const std::vector<uint8_t> automatic = current_image(f.ctx);
    const double eye[3] = {-3, 9, 12}, target[3] = {1, 1, 1}, up[3] = {0, 1, 0};
    REQUIRE(fluidray_set_camera(f.ctx, eye, target, up, 23.0) == FLUIDRAY_SUCCESS);
    REQUIRE(fluidray_render_again(f.ctx) == FLUIDRAY_SUCCESS);
    CHECK(current_image(f.ctx) != automatic);
    REQUIRE(fluidray_set_camera_auto(f.ctx) == FLUIDRAY_SUCCESS);
    REQUIRE(fluidray_render_again(f.ctx) == FLUIDRAY_SUCCESS);
    CHECK(current_image(f.ctx) == automatic);
    // And through a new frame too.
    REQUIRE(fluidray_set_camera(f.ctx, eye, target, up, 23.0) == FLUIDRAY_SUCCESS);
    REQUIRE(fluidray_set_camera_auto(f.ctx) == FLUIDRAY_SUCCESS);
    REQUIRE(fluidray_execute(f.ctx, &f.frame) == FLUIDRAY_SUCCESS);
    CHECK(current_image(f.ctx) == automatic);
}

TEST_CASE("a frame without particles renders the background and succeeds", "[abi][issue13]") {
    Fixture f;
    REQUIRE(fluidray_set_keep_image(f.ctx, 1) == FLUIDRAY_SUCCESS);
    REQUIRE(fluidray_set_color_map(f.ctx, "pressure", FLUIDRAY_COLORMAP_VIRIDIS, 0, 1, 1) ==
            FLUIDRAY_SUCCESS);
    REQUIRE(fluidray_execute(f.ctx, &f.frame) == FLUIDRAY_SUCCESS);
    const std::vector<uint8_t> full = current_image(f.ctx);
    CHECK(lit_pixels(full) > 100); // measured 138 of 768 at 32x24
    // A drained tank: owned_count 0 and no arrays at all.
    fluidray_frame empty;
    REQUIRE(fluidray_frame_init(&empty) == FLUIDRAY_SUCCESS);
    empty.step = 9;
    CHECK(fluidray_execute(f.ctx, &empty) == FLUIDRAY_SUCCESS);
    INFO(f.error());
    const std::vector<uint8_t> background = current_image(f.ctx);
    CHECK(background.size() == full.size());
    CHECK(lit_pixels(background) == 0);
    CHECK(std::memcmp(&background[0], &full[0], 4) == 0);
    fluidray_info info;
    REQUIRE(fluidray_get_info(f.ctx, &info) == FLUIDRAY_SUCCESS);
    CHECK(info.last_status == FLUIDRAY_SUCCESS);
    CHECK(info.last_particles == 0);
    CHECK(info.last_step == 9);
    // Re-rendering the empty model works too, and the next full frame is the first image.
    CHECK(fluidray_render_again(f.ctx) == FLUIDRAY_SUCCESS);
    REQUIRE(fluidray_execute(f.ctx, &f.frame) == FLUIDRAY_SUCCESS);
    CHECK(current_image(f.ctx) == full);
}

TEST_CASE("the colour attribute is checked up front; a huge value stretches the range",
          "[abi][issue13]") {
    Fixture f;
    REQUIRE(fluidray_set_keep_image(f.ctx, 1) == FLUIDRAY_SUCCESS);
    test_particle& p = f.particles[11];
    const float saved = p.pressure;
    SECTION("not coloured by: accepted") {
        p.pressure = std::numeric_limits<float>::quiet_NaN();
        CHECK(fluidray_execute(f.ctx, &f.frame) == FLUIDRAY_SUCCESS);
    }
    SECTION("coloured by: NaN and Inf are bad arguments naming the attribute") {
        REQUIRE(fluidray_set_color_map(f.ctx, "Pressure", FLUIDRAY_COLORMAP_VIRIDIS, 0, 1, 1) ==
                FLUIDRAY_SUCCESS);
        for (float bad :
             {std::numeric_limits<float>::quiet_NaN(), -std::numeric_limits<float>::infinity()}) {
            p.pressure = bad;
            f.expect_failure(FLUIDRAY_ERROR_INVALID_ARGUMENT,
                             "attribute 'pressure' (colour mapped) has a non-finite value",
                             [&] { p.pressure = saved; });
        }
    }
    SECTION("a huge finite value takes the top of the automatic range") {
        // float attributes cannot exceed float range; a double one can, and is refused.
        std::vector<double> values(static_cast<std::size_t>(f.n));
        for (std::size_t i = 0; i < values.size(); ++i)
            values[i] = f.particles[i].pressure;
        fluidray_attribute a = {"p64", {values.data(), FLUIDRAY_TYPE_FLOAT64, 1, 0}};
        f.frame.attributes = &a;
        REQUIRE(fluidray_set_color_map(f.ctx, "p64", FLUIDRAY_COLORMAP_VIRIDIS, 0, 1, 1) ==
                FLUIDRAY_SUCCESS);
        REQUIRE(fluidray_execute(f.ctx, &f.frame) == FLUIDRAY_SUCCESS);
        const std::vector<uint8_t> normal = current_image(f.ctx);
        values[11] = 1e300;
        CHECK(fluidray_execute(f.ctx, &f.frame) == FLUIDRAY_ERROR_INVALID_ARGUMENT);
        CHECK(f.error().find("attribute 'p64' (colour mapped) has a value beyond float range "
                             "1e+300 at index 11") != std::string::npos);
        // 1e30 fits a float: the automatic range becomes [min, 1e30], so every other particle
        // maps to the bottom of the colormap: the same image as that explicit range.
        values[11] = 1e30;
        REQUIRE(fluidray_execute(f.ctx, &f.frame) == FLUIDRAY_SUCCESS);
        const std::vector<uint8_t> stretched = current_image(f.ctx);
        CHECK(stretched != normal);
        double lo = values[0];
        for (double v : values)
            lo = std::min(lo, v);
        REQUIRE(fluidray_set_color_map(f.ctx, "p64", FLUIDRAY_COLORMAP_VIRIDIS, lo, 1e30, 0) ==
                FLUIDRAY_SUCCESS);
        REQUIRE(fluidray_execute(f.ctx, &f.frame) == FLUIDRAY_SUCCESS);
        CHECK(current_image(f.ctx) == stretched);
    }
}
#endif

TEST_CASE("documented limits: image size, attribute names, neighbour pairs, finite times",
          "[abi][issue13]") {
    Fixture f;
    fluidray_config c;
    fluidray_config_init(&c);
    fluidray_context ctx = nullptr;
    c.width = 16384;
    c.height = 1;
    CHECK(fluidray_context_create(&c, &ctx) == FLUIDRAY_SUCCESS);
    CHECK(fluidray_context_destroy(ctx) == FLUIDRAY_SUCCESS);
    c.width = 16385;
    CHECK(fluidray_context_create(&c, &ctx) == FLUIDRAY_ERROR_INVALID_ARGUMENT);
    CHECK(std::string(fluidray_get_last_error(nullptr)) ==
          "fluidray_context_create: config->width is 16385, must be 1..16384 pixels");
    CHECK(fluidray_set_image_size(f.ctx, 16384, 16384) == FLUIDRAY_SUCCESS);
    CHECK(fluidray_set_image_size(f.ctx, 1, 16385) == FLUIDRAY_ERROR_INVALID_ARGUMENT);
    CHECK(f.error() == "fluidray_set_image_size: height is 16385, must be 1..16384 pixels");
    CHECK(fluidray_set_image_size(f.ctx, 32, 24) == FLUIDRAY_SUCCESS);

    f.pressure.name = "";
    f.expect_failure(FLUIDRAY_ERROR_INVALID_ARGUMENT, "frame->attributes[0].name is NULL or empty");
    f.frame.attribute_count = 1025; // refused before any entry is read
    f.expect_failure(FLUIDRAY_ERROR_INVALID_ARGUMENT,
                     "frame->attribute_count is 1025, more than 1024");
    std::vector<int32_t> offsets(static_cast<std::size_t>(f.n) + 1, 0);
    f.frame.neighbour_offsets = {offsets.data(), FLUIDRAY_TYPE_INT32, 1, 0};
    f.expect_failure(FLUIDRAY_ERROR_INVALID_ARGUMENT,
                     "frame->neighbour_indices.data is NULL but frame->neighbour_offsets is given");
    f.frame.neighbour_indices = {offsets.data(), FLUIDRAY_TYPE_INT32, 1, 0};
    f.expect_failure(FLUIDRAY_ERROR_INVALID_ARGUMENT,
                     "frame->neighbour_offsets.data is NULL but frame->neighbour_indices is given");
    for (double bad :
         {std::numeric_limits<double>::quiet_NaN(), std::numeric_limits<double>::infinity()}) {
        f.frame.time = bad;
        f.expect_failure(FLUIDRAY_ERROR_INVALID_ARGUMENT, "frame->time is not finite");
        f.frame.solver_step_s = -bad;
        f.expect_failure(FLUIDRAY_ERROR_INVALID_ARGUMENT, "frame->solver_step_s is not finite");
    }
}

namespace {

// The message fluidray_context_create gives for config (empty when it succeeds).
std::string create_error(const fluidray_config& config, fluidray_status* status = nullptr) {
    fluidray_context ctx = nullptr;
    const fluidray_status s = fluidray_context_create(&config, &ctx);
    if (status != nullptr) *status = s;
    if (ctx != nullptr) fluidray_context_destroy(ctx);
    return s == FLUIDRAY_SUCCESS ? std::string() : std::string(fluidray_get_last_error(nullptr));
}

} // namespace

TEST_CASE("the live service's config fields are checked, each message naming its field",
          "[abi][misuse][issue8]") {
    const std::string create = "fluidray_context_create: ";
    const std::string long_endpoint = "tcp://127.0.0.1:" + std::string(1009, '1');
    struct Case {
        std::function<void(fluidray_config&)> spoil;
        std::string message;
    };
    const std::vector<Case> cases = {
        {[](fluidray_config& c) { c.serve_endpoint = ""; },
         "config->serve_endpoint is ''; it must start with \"tcp://\" or \"ipc://\" (NULL = no "
         "server)"},
        {[](fluidray_config& c) { c.serve_endpoint = "http://127.0.0.1:80"; },
         "config->serve_endpoint is 'http://127.0.0.1:80'; it must start with \"tcp://\" or "
         "\"ipc://\" (NULL = no server)"},
        {[&](fluidray_config& c) { c.serve_endpoint = long_endpoint.c_str(); },
         "config->serve_endpoint is 1025 characters long, more than 1024"},
        {[](fluidray_config& c) { c.serve_allow_remote = 2; },
         "config->serve_allow_remote is 2, must be 0 or 1"},
        {[](fluidray_config& c) { c.serve_max_clients = -1; },
         "config->serve_max_clients is -1; it must be in 1..1024 (0 = the default 64)"},
        {[](fluidray_config& c) { c.serve_max_clients = 1025; },
         "config->serve_max_clients is 1025; it must be in 1..1024 (0 = the default 64)"},
        {[](fluidray_config& c) { c.serve_secret_key_file = "server.key"; },
         "config->serve_secret_key_file is set but config->serve_allow_list_file is NULL; CURVE "
         "needs both (or neither)"},
        {[](fluidray_config& c) { c.serve_allow_list_file = "allow.txt"; },
         "config->serve_allow_list_file is set but config->serve_secret_key_file is NULL; CURVE "
         "needs both (or neither)"},
        {[](fluidray_config& c) {
             c.serve_secret_key_file = "";
             c.serve_allow_list_file = "allow.txt";
         },
         "config->serve_secret_key_file is empty; it names the key file (NULL = no CURVE)"},
        {[](fluidray_config& c) {
             c.serve_secret_key_file = "server.key";
             c.serve_allow_list_file = "";
         },
         "config->serve_allow_list_file is empty; it names the list (NULL = no CURVE)"},
        {[](fluidray_config& c) { c.serve_heartbeat_s = -1; },
         "config->serve_heartbeat_s is -1; it must be in (0, 60] (0 = the default 1 s)"},
        {[](fluidray_config& c) { c.serve_heartbeat_s = 60.5; },
         "config->serve_heartbeat_s is 60.5; it must be in (0, 60] (0 = the default 1 s)"},
        {[](fluidray_config& c) { c.serve_heartbeat_s = std::nan(""); },
         "config->serve_heartbeat_s is nan; it must be in (0, 60] (0 = the default 1 s)"},
        {[](fluidray_config& c) { c.serve_timeout_s = 1; },
         "config->serve_timeout_s is 1; it must be above config->serve_heartbeat_s (1 s) and at "
         "most 3600 s (0 = the default 5 s)"},
        {[](fluidray_config& c) { c.serve_heartbeat_s = 10; }, // the default 5 s is too short
         "config->serve_timeout_s is 0; it must be above config->serve_heartbeat_s (10 s) and at "
         "most 3600 s (0 = the default 5 s)"},
        {[](fluidray_config& c) { c.serve_timeout_s = 3601; },
         "config->serve_timeout_s is 3601; it must be above config->serve_heartbeat_s (1 s) and "
         "at most 3600 s (0 = the default 5 s)"},
        {[](fluidray_config& c) { c.serve_timeout_s = -std::numeric_limits<double>::infinity(); },
         "config->serve_timeout_s is -inf; it must be above config->serve_heartbeat_s (1 s) and "
         "at most 3600 s (0 = the default 5 s)"},
        {[](fluidray_config& c) { c.async = -1; }, "config->async is -1, must be 0 or 1"},
        {[](fluidray_config& c) { c.reduced_scale = 9; },
         "config->reduced_scale is 9; it must be in 1..8 (0 = the default 2)"},
        {[](fluidray_config& c) { c.reduced_scale = -2; },
         "config->reduced_scale is -2; it must be in 1..8 (0 = the default 2)"},
        {[](fluidray_config& c) { c.tolerance = -1; },
         "config->tolerance is -1; it must be finite and >= 0 (0 = the default settings)"},
        {[](fluidray_config& c) { c.tolerance = std::numeric_limits<double>::quiet_NaN(); },
         "config->tolerance is nan; it must be finite and >= 0 (0 = the default settings)"},
    };
    for (const Case& k : cases) {
        fluidray_config c;
        REQUIRE(fluidray_config_init(&c) == FLUIDRAY_SUCCESS);
        k.spoil(c);
        fluidray_status status = FLUIDRAY_SUCCESS;
        CHECK(create_error(c, &status) == create + k.message);
        CHECK(status == FLUIDRAY_ERROR_INVALID_ARGUMENT);
    }
    // The limits themselves are accepted (no endpoint: nothing is bound).
    fluidray_config c;
    REQUIRE(fluidray_config_init(&c) == FLUIDRAY_SUCCESS);
    c.serve_max_clients = 1024;
    c.serve_heartbeat_s = 60;
    c.serve_timeout_s = 3600;
    c.reduced_scale = 8;
    c.serve_allow_remote = 1;
    c.async = 1;
    CHECK(create_error(c) == "");
    c.serve_max_clients = 1;
    c.serve_heartbeat_s = 0.01;
    c.serve_timeout_s = 0.02;
    c.reduced_scale = 1;
    CHECK(create_error(c) == "");
}

TEST_CASE("a config from an API 0.2 header (168 bytes) works; nothing beyond it is read",
          "[abi][misuse][struct_size][issue8]") {
    // The caller's struct ends at 168 bytes; what follows in memory is not its own.
    fluidray_config c;
    std::memset(&c, 0xff, sizeof c);
    REQUIRE(fluidray_config_init_sized(&c, 168) == FLUIDRAY_SUCCESS);
    CHECK(c.struct_size == 168);
    CHECK(c.width == 1920);
    CHECK(c.async == -1); // not written: beyond the caller's size
    fluidray_context ctx = nullptr;
    REQUIRE(fluidray_context_create(&c, &ctx) == FLUIDRAY_SUCCESS);
    // And an API 0.2 info (128 bytes) gets only its 128.
    fluidray_info info;
    std::memset(&info, 0xee, sizeof info);
    REQUIRE(fluidray_get_info_sized(ctx, &info, 128) == FLUIDRAY_SUCCESS);
    CHECK(info.struct_size == 128);
    CHECK(info.last_step == -1);
    CHECK(info.async == static_cast<int32_t>(0xeeeeeeee));
    REQUIRE(fluidray_get_info(ctx, &info) == FLUIDRAY_SUCCESS);
    CHECK(info.struct_size == sizeof info);
    CHECK(info.async == 0);
    CHECK(info.server_clients == 0);
    CHECK(info.frames_skipped == 0);
    CHECK(info.frames_published == 0);
    CHECK(info.blocked_s == 0.0);
    CHECK(fluidray_context_destroy(ctx) == FLUIDRAY_SUCCESS);
}

TEST_CASE("fluidray_next_command checks its struct and gives NONE without a server",
          "[abi][misuse][struct_size][issue8]") {
    Fixture f;
    fluidray_command command;
    std::memset(&command, 0x5a, sizeof command);
    REQUIRE(fluidray_next_command(f.ctx, &command) == FLUIDRAY_SUCCESS);
    CHECK(command.struct_size == sizeof command);
    CHECK(command.kind == FLUIDRAY_COMMAND_NONE);
    CHECK(command.seq == 0);
    CHECK(command.value == 0.0);
    CHECK(std::string(command.name).empty());
    CHECK(std::all_of(std::begin(command.name), std::end(command.name),
                      [](char ch) { return ch == '\0'; }));

    CHECK(fluidray_next_command(f.ctx, nullptr) == FLUIDRAY_ERROR_INVALID_ARGUMENT);
    CHECK(f.error() == "fluidray_next_command: command is NULL");
    for (uint32_t bad : {0u, 8u, 80u, 92u, 1032u}) {
        std::memset(&command, 0x5a, sizeof command);
        CHECK(fluidray_next_command_sized(f.ctx, &command, bad) == FLUIDRAY_ERROR_INVALID_ARGUMENT);
        const std::string message = f.error();
        INFO("struct_size " << bad << ": " << message);
        CHECK(message.find("fluidray_next_command: struct_size is " + std::to_string(bad)) == 0);
        CHECK(command.struct_size == 0x5a5a5a5a); // nothing written
    }
    // A newer header's command: the tail is zeroed, struct_size is the caller's.
    Grown<fluidray_command> g;
    std::memset(&g, 0xcd, sizeof g);
    REQUIRE(fluidray_next_command_sized(f.ctx, &g.known, sizeof g) == FLUIDRAY_SUCCESS);
    CHECK(g.known.struct_size == sizeof g);
    CHECK(g.known.kind == FLUIDRAY_COMMAND_NONE);
    CHECK(g.newer[0] == 0);
    CHECK(g.newer[1] == 0);
}

TEST_CASE("fluidray_declare_parameter checks name, range, value and description",
          "[abi][misuse][issue8]") {
    Fixture f;
    const std::string rule = "; it must be 1..63 characters of [A-Za-z0-9_.-]";
    const std::string name63(63, 'n');
    const std::string name64(64, 'n');
    const std::string text256(256, 'd');
    const std::string text257(257, 'd');
    const double nan = std::numeric_limits<double>::quiet_NaN();
    const double inf = std::numeric_limits<double>::infinity();
    struct Case {
        const char* name;
        double min, max, value;
        const char* description;
        std::string message;
    };
    const std::vector<Case> cases = {
        {nullptr, 0, 1, 0.5, nullptr, "name is NULL" + rule},
        {"", 0, 1, 0.5, nullptr, "name is 0 characters long" + rule},
        {name64.c_str(), 0, 1, 0.5, nullptr, "name is 64 characters long" + rule},
        {"time step", 0, 1, 0.5, nullptr,
         "name 'time step' has a character other than [A-Za-z0-9_.-] at index 4"},
        {"dt/2", 0, 1, 0.5, nullptr,
         "name 'dt/2' has a character other than [A-Za-z0-9_.-] at index 2"},
        {"d\xc3\xa9", 0, 1, 0.5, nullptr,
         "name 'd\xc3\xa9' has a character other than [A-Za-z0-9_.-] at index 1"},
        {"a\tb", 0, 1, 0.5, nullptr, // control bytes are escaped in every message
         "name 'a\\x09b' has a character other than [A-Za-z0-9_.-] at index 1"},
        {"dt", nan, 1, 0.5, nullptr, "min is not finite"},
        {"dt", 0, inf, 0.5, nullptr, "max is not finite"},
        {"dt", 1, 1, 1, nullptr, "min (1.000000) must be below max (1.000000)"},
        {"dt", 2, 1, 1.5, nullptr, "min (2.000000) must be below max (1.000000)"},
        {"dt", 0, 1, nan, nullptr, "value is not finite"},
        {"dt", 0, 1, 1.5, nullptr, "value 1.500000 is outside [min, max] = [0.000000, 1.000000]"},
        {"dt", 0, 1, -0.25, nullptr,
         "value -0.250000 is outside [min, max] = [0.000000, 1.000000]"},
        {"dt", 0, 1, 0.5, text257.c_str(), "description is 257 characters long, more than 256"},
    };
    for (const Case& k : cases) {
        CHECK(fluidray_declare_parameter(f.ctx, k.name, k.min, k.max, k.value, k.description) ==
              FLUIDRAY_ERROR_INVALID_ARGUMENT);
        CHECK(f.error() == "fluidray_declare_parameter: " + k.message);
    }
    // Accepted: the whole alphabet, 63 characters, the range's ends, NULL and 256-character
    // descriptions; declaring again updates. Without a server these are no-ops.
    CHECK(fluidray_declare_parameter(f.ctx, "Inflow.speed-2_m", -1, 1, -1, nullptr) ==
          FLUIDRAY_SUCCESS);
    CHECK(fluidray_declare_parameter(f.ctx, name63.c_str(), -1, 1, 1, text256.c_str()) ==
          FLUIDRAY_SUCCESS);
    CHECK(fluidray_declare_parameter(f.ctx, name63.c_str(), -1, 1, 0, "") == FLUIDRAY_SUCCESS);
    CHECK(f.error().empty());
}

TEST_CASE("without a server: no endpoint, fluidray_wait succeeds at once",
          "[abi][misuse][issue8]") {
    Fixture f;
    CHECK(fluidray_get_server_endpoint(f.ctx, nullptr) == FLUIDRAY_ERROR_INVALID_ARGUMENT);
    CHECK(f.error() == "fluidray_get_server_endpoint: endpoint is NULL");
    const char* endpoint = nullptr;
    REQUIRE(fluidray_get_server_endpoint(f.ctx, &endpoint) == FLUIDRAY_SUCCESS);
    REQUIRE(endpoint != nullptr);
    CHECK(std::string(endpoint).empty());

    CHECK(fluidray_wait(f.ctx) == FLUIDRAY_SUCCESS); // nothing ran yet
    REQUIRE(fluidray_execute(f.ctx, &f.frame) == FLUIDRAY_SUCCESS);
    CHECK(fluidray_wait(f.ctx) == FLUIDRAY_SUCCESS);
    // wait is a frame call: it records its status like execute does.
    f.frame.owned_count = -1;
    CHECK(fluidray_execute(f.ctx, &f.frame) == FLUIDRAY_ERROR_INVALID_ARGUMENT);
    fluidray_info info;
    REQUIRE(fluidray_get_info(f.ctx, &info) == FLUIDRAY_SUCCESS);
    CHECK(info.last_status == FLUIDRAY_ERROR_INVALID_ARGUMENT);
    CHECK(info.frames_failed == 1);
    CHECK(info.blocked_s >= 0.0);
    CHECK(info.async == 0);
    CHECK(fluidray_wait(f.ctx) == FLUIDRAY_SUCCESS);
    REQUIRE(fluidray_get_info(f.ctx, &info) == FLUIDRAY_SUCCESS);
    CHECK(info.last_status == FLUIDRAY_SUCCESS);
    CHECK(info.frames_failed == 1);
}

#ifdef FLUIDRAY_TEST_STUB
TEST_CASE("the stub has no frame server and runs async frames in the call", "[abi][stub][issue8]") {
    fluidray_config c;
    REQUIRE(fluidray_config_init(&c) == FLUIDRAY_SUCCESS);
    c.serve_endpoint = "tcp://127.0.0.1:*";
    fluidray_status status = FLUIDRAY_SUCCESS;
    CHECK(create_error(c, &status) == "fluidray_context_create: the stub backend has no frame "
                                      "server (config->serve_endpoint)");
    CHECK(status == FLUIDRAY_ERROR_UNSUPPORTED);
    // The form is checked first, as in libfluidray.
    c.serve_endpoint = "tcp:/x";
    CHECK(create_error(c, &status).find("config->serve_endpoint is 'tcp:/x'") != std::string::npos);
    CHECK(status == FLUIDRAY_ERROR_INVALID_ARGUMENT);

    REQUIRE(fluidray_config_init(&c) == FLUIDRAY_SUCCESS);
    c.async = 1;
    fluidray_context ctx = nullptr;
    REQUIRE(fluidray_context_create(&c, &ctx) == FLUIDRAY_SUCCESS);
    std::vector<test_particle> p(4 * 4 * 4);
    fluidray_attribute a;
    fluidray_frame frame;
    test_frame(&frame, p.data(), test_block(p.data(), 4, 4, 4, 1.0), &a, 0);
    CHECK(fluidray_execute(ctx, &frame) == FLUIDRAY_SUCCESS);
    CHECK(fluidray_wait(ctx) == FLUIDRAY_SUCCESS);
    fluidray_info info;
    REQUIRE(fluidray_get_info(ctx, &info) == FLUIDRAY_SUCCESS);
    CHECK(info.async == 0); // nothing runs in the background
    CHECK(info.frames_processed == 1);
    CHECK(info.frames_skipped == 0);
    CHECK(info.blocked_s > 0.0);
    CHECK(fluidray_context_destroy(ctx) == FLUIDRAY_SUCCESS);
}
#endif

TEST_CASE("ghosts by global id (particle_id): checked like the owner arrays, each message "
          "naming the field",
          "[abi][misuse][issue19]") {
    Fixture f;
    // The last 16 particles as ghosts carrying the ids of owned particles 0..15: at one rank
    // every ghost is a periodic image, here given by id alone (no owners, no flags).
    const int64_t owned = f.n - 16;
    std::vector<int64_t> id(static_cast<std::size_t>(f.n));
    for (int64_t i = 0; i < f.n; ++i)
        id[static_cast<std::size_t>(i)] = 1000 + (i < owned ? i : i - owned);
    auto apply = [&] {
        f.frame.owned_count = owned;
        f.frame.ghost_count = 16;
        f.frame.particle_id = {id.data(), FLUIDRAY_TYPE_INT64, 1, 0};
    };
    apply();
    REQUIRE(fluidray_execute(f.ctx, &f.frame) == FLUIDRAY_SUCCESS);
    INFO(f.error());
    auto at = [&](int64_t i) { return id[static_cast<std::size_t>(i)]; };
    const int64_t ghost2 = owned + 2;

    SECTION("shapes (adaptor)") {
        apply();
        f.frame.particle_id.type = FLUIDRAY_TYPE_INT32;
        f.expect_failure(FLUIDRAY_ERROR_INVALID_ARGUMENT,
                         "frame->particle_id.type is int32, must be int64");
        apply();
        f.frame.particle_id.components = 2;
        f.expect_failure(FLUIDRAY_ERROR_INVALID_ARGUMENT, "frame->particle_id.components is 2");
        apply();
        f.frame.particle_id.stride = 4;
        f.expect_failure(FLUIDRAY_ERROR_INVALID_ARGUMENT, "frame->particle_id.stride is 4");
    }
    SECTION("data (validate): a repeated, a negative and an unknown id") {
        id[3] = at(1);
        apply();
        f.expect_failure(FLUIDRAY_ERROR_INVALID_ARGUMENT,
                         "frame->particle_id is 1001 at particle 3, the id of owned particle 1 "
                         "too: ids are distinct over all ranks' owned particles",
                         [&] { id[3] = 1003; });
        id[0] = -5;
        apply();
        f.expect_failure(FLUIDRAY_ERROR_INVALID_ARGUMENT,
                         "frame->particle_id is -5 at particle 0, must be >= 0",
                         [&] { id[0] = 1000; });
        id[static_cast<std::size_t>(ghost2)] = 99;
        apply();
        f.expect_failure(FLUIDRAY_ERROR_INVALID_ARGUMENT,
                         "frame->particle_id is 99 at ghost 2 (frame index " +
                             std::to_string(ghost2) +
                             "), but no rank owns a particle with that id",
                         [&] { id[static_cast<std::size_t>(ghost2)] = 1002; });
        // Two images of one particle are fine (a particle at a periodic corner has several).
        id[static_cast<std::size_t>(owned + 1)] = at(owned);
        apply();
        CHECK(fluidray_execute(f.ctx, &f.frame) == FLUIDRAY_SUCCESS);
    }
    SECTION("an API 0.5 frame (struct_size 312) never reads particle_id") {
        id[0] = -5; // would be refused if it were read
        apply();
        f.frame.struct_size = 312;
        CHECK(fluidray_execute(f.ctx, &f.frame) == FLUIDRAY_SUCCESS);
    }
}
