// The live service through the C ABI against libfluidray (issue 8): a context with a frame
// server (endpoint, no command, the port released at destroy), server errors as clear errors of
// fluidray_context_create, and asynchronous frames (the image of a synchronous frame even when
// the solver overwrites its arrays at once; bad input still this call's error; a background
// error returned by the next call). Loopback only; no client connects here (tests/server and
// tests/integration/live do).
#include "fluidray/fluidray.h"
#include "particles.h"
#include <catch2/catch.hpp>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <limits>
#include <string>
#include <thread>
#include <unistd.h>
#include <vector>

namespace {

constexpr int32_t width = 48, height = 32;

// A context without MPI and a block of particles to hand it.
struct Solver {
    fluidray_context ctx = nullptr;
    std::vector<test_particle> particles = std::vector<test_particle>(10 * 8 * 8);
    fluidray_attribute pressure{};
    fluidray_frame frame{};
    int64_t n = 0;

    // keep_image, an explicit camera (so a changed shape cannot hide behind the automatic
    // framing) and colour by pressure; `edit` changes the config before creation.
    template <class Edit> explicit Solver(Edit&& edit) {
        fluidray_config c;
        REQUIRE(fluidray_config_init(&c) == FLUIDRAY_SUCCESS);
        c.width = width;
        c.height = height;
        c.threads = 1;
        c.keep_image = 1;
        c.color_by = "pressure";
        c.camera_auto = 0;
        c.eye[0] = 1.8, c.eye[1] = 4.0, c.eye[2] = 9.0;
        c.target[0] = 1.8, c.target[1] = 0.8, c.target[2] = 1.4;
        edit(c);
        const fluidray_status s = fluidray_context_create(&c, &ctx);
        INFO(fluidray_get_last_error(nullptr));
        REQUIRE(s == FLUIDRAY_SUCCESS);
        n = test_block(particles.data(), 10, 8, 8, 1.0);
        test_frame(&frame, particles.data(), n, &pressure, 1);
    }
    Solver() : Solver([](fluidray_config&) {}) {}
    ~Solver() {
        if (ctx != nullptr) fluidray_context_destroy(ctx);
    }
    std::string error() { return fluidray_get_last_error(ctx); }
    fluidray_info info() {
        fluidray_info i;
        REQUIRE(fluidray_get_info(ctx, &i) == FLUIDRAY_SUCCESS);
        return i;
    }
    std::vector<uint8_t> image() {
        const uint8_t* rgba = nullptr;
        int32_t w = 0, h = 0;
        REQUIRE(fluidray_get_image(ctx, &rgba, &w, &h) == FLUIDRAY_SUCCESS);
        REQUIRE((rgba != nullptr && w == width && h == height));
        return std::vector<uint8_t>(rgba, rgba + 4 * w * h);
    }
    // What a solver does to its arrays in the next step: every value changes.
    void advance() {
        for (test_particle& p : particles) {
            p.x[1] *= 0.5f;
            p.v[0] += 1.0f;
            p.kind = FLUIDRAY_KIND_INNER;
            p.pressure = -p.pressure;
        }
    }
};

std::string endpoint_of(fluidray_context ctx) {
    const char* e = nullptr;
    REQUIRE(fluidray_get_server_endpoint(ctx, &e) == FLUIDRAY_SUCCESS);
    REQUIRE(e != nullptr);
    return e;
}

// Creation with this endpoint (and key files) must fail with a "server: " message.
void expect_server_error(const char* endpoint, const char* key_file = nullptr,
                         const char* allow_file = nullptr) {
    fluidray_config c;
    REQUIRE(fluidray_config_init(&c) == FLUIDRAY_SUCCESS);
    c.serve_endpoint = endpoint;
    c.serve_secret_key_file = key_file;
    c.serve_allow_list_file = allow_file;
    fluidray_context ctx = reinterpret_cast<fluidray_context>(1);
    const fluidray_status s = fluidray_context_create(&c, &ctx);
    const std::string message = fluidray_get_last_error(nullptr);
    INFO("endpoint " << endpoint << ": " << fluidray_status_string(s) << ": " << message);
    CHECK((s == FLUIDRAY_ERROR_IO || s == FLUIDRAY_ERROR_INVALID_ARGUMENT));
    CHECK(ctx == nullptr);
    CHECK(message.rfind("fluidray_context_create: server: ", 0) == 0);
    if (ctx != nullptr && ctx != reinterpret_cast<fluidray_context>(1))
        fluidray_context_destroy(ctx);
}

} // namespace

TEST_CASE("a frame server on a free loopback port; nobody watching means nothing rendered",
          "[abi][serve][issue8]") {
    Solver s([](fluidray_config& c) {
        c.serve_endpoint = "tcp://127.0.0.1:*";
        c.keep_image = 0;
    });
    const std::string endpoint = endpoint_of(s.ctx);
    INFO("endpoint " << endpoint);
    REQUIRE(endpoint.rfind("tcp://127.0.0.1:", 0) == 0);
    const std::string port = endpoint.substr(std::strlen("tcp://127.0.0.1:"));
    CHECK(port.find_first_not_of("0123456789") == std::string::npos);
    CHECK(std::stoi(port) > 0);

    CHECK(fluidray_declare_parameter(s.ctx, "inflow.speed", 0, 2, 1, "m/s") == FLUIDRAY_SUCCESS);
    fluidray_command command;
    REQUIRE(fluidray_next_command(s.ctx, &command) == FLUIDRAY_SUCCESS);
    CHECK(command.kind == FLUIDRAY_COMMAND_NONE);
    CHECK(command.seq == 0);
    CHECK(std::string(command.name).empty());
    CHECK(fluidray_wait(s.ctx) == FLUIDRAY_SUCCESS);
    CHECK(fluidray_execute(s.ctx, &s.frame) == FLUIDRAY_SUCCESS);
    const fluidray_info info = s.info();
    CHECK(info.server_clients == 0);
    CHECK(info.frames_processed == 1);
    CHECK(info.frames_rendered == 0);
    CHECK(info.frames_published == 0);

    // The port is taken while the context lives, and free again after destroy.
    expect_server_error(endpoint.c_str());
    CHECK(fluidray_context_destroy(s.ctx) == FLUIDRAY_SUCCESS);
    s.ctx = nullptr;
    Solver again([&](fluidray_config& c) { c.serve_endpoint = endpoint.c_str(); });
    CHECK(endpoint_of(again.ctx) == endpoint);
}

TEST_CASE("an ipc endpoint is served as given", "[abi][serve][issue8]") {
    const std::string path = "abi_serve_" + std::to_string(::getpid()) + ".sock";
    const std::string endpoint = "ipc://" + path;
    {
        Solver s([&](fluidray_config& c) { c.serve_endpoint = endpoint.c_str(); });
        CHECK(endpoint_of(s.ctx) == endpoint);
    }
    std::remove(path.c_str()); // ZeroMQ leaves the socket file behind
}

TEST_CASE("server errors fail fluidray_context_create with a 'server: ' message",
          "[abi][serve][issue8]") {
    // Another interface only when asked for (serve_allow_remote); TEST-NET-1, never bound.
    expect_server_error("tcp://192.0.2.1:5555");
    expect_server_error("tcp://127.0.0.1");       // no port
    expect_server_error("tcp://127.0.0.1:70000"); // no such port
    expect_server_error("ipc:///nonexistent-dir-of-fluidray/x.sock");
    // CURVE: unreadable key files, a key file without a key.
    expect_server_error("tcp://127.0.0.1:*", "/nonexistent/server.key", "/nonexistent/allow.txt");
    const std::string junk = "abi_serve_junk.key";
    std::ofstream(junk) << "not a key\n";
    expect_server_error("tcp://127.0.0.1:*", junk.c_str(), junk.c_str());
    std::remove(junk.c_str());
}

TEST_CASE("async: execute returns, the frame is the synchronous one whatever the solver does "
          "next",
          "[abi][serve][async][issue8]") {
    Solver sync;
    Solver async([](fluidray_config& c) { c.async = 1; });
    REQUIRE(fluidray_execute(sync.ctx, &sync.frame) == FLUIDRAY_SUCCESS);
    const std::vector<uint8_t> expected = sync.image();
    const fluidray_info si = sync.info();
    CHECK(si.async == 0);
    CHECK(si.blocked_s >= si.render_s); // the synchronous call contains the render

    async.frame.step = 3;
    REQUIRE(fluidray_execute(async.ctx, &async.frame) == FLUIDRAY_SUCCESS);
    async.advance(); // at once: the frame must have copied what it needs
    REQUIRE(fluidray_wait(async.ctx) == FLUIDRAY_SUCCESS);
    CHECK(async.image() == expected);
    fluidray_info ai = async.info();
    CHECK(ai.async == 1);
    CHECK(ai.last_step == 3);
    CHECK(ai.frames_rendered == 1);
    CHECK(ai.frames_skipped == 0);
    CHECK(ai.blocked_s >= 0.0);
    // Reported, not bounded (a loaded machine): what the solver waited against the work.
    std::printf("sync blocked_s %.4f (preprocess %.4f + render %.4f); async blocked_s %.4f\n",
                si.blocked_s, si.preprocess_s, si.render_s, ai.blocked_s);

    // Bad input is still this call's error, and the next good frame works.
    const float saved = async.particles[5].x[2];
    async.particles[5].x[2] = std::numeric_limits<float>::quiet_NaN();
    CHECK(fluidray_execute(async.ctx, &async.frame) == FLUIDRAY_ERROR_INVALID_ARGUMENT);
    CHECK(async.error().find("frame->position has a non-finite value at index 5") !=
          std::string::npos);
    async.particles[5].x[2] = saved;
    CHECK(fluidray_execute(async.ctx, &async.frame) == FLUIDRAY_SUCCESS);
    CHECK(fluidray_wait(async.ctx) == FLUIDRAY_SUCCESS);
    CHECK(fluidray_wait(async.ctx) == FLUIDRAY_SUCCESS); // nothing running: at once

    // Frames handed over while one runs are skipped, never queued: every one is either
    // rendered or skipped.
    ai = async.info();
    const int64_t before = ai.frames_rendered + ai.frames_skipped;
    for (int k = 0; k < 6; ++k) {
        async.frame.step = 10 + k;
        REQUIRE(fluidray_execute(async.ctx, &async.frame) == FLUIDRAY_SUCCESS);
    }
    REQUIRE(fluidray_wait(async.ctx) == FLUIDRAY_SUCCESS);
    ai = async.info();
    CHECK(ai.frames_rendered + ai.frames_skipped == before + 6);
    std::printf("6 frames in a row: %lld rendered, %lld skipped\n",
                static_cast<long long>(ai.frames_rendered - 2),
                static_cast<long long>(ai.frames_skipped));
}

TEST_CASE("async: a background frame's error is returned by the next call",
          "[abi][async][issue8]") {
    // out_dir below a regular file cannot be created: the write fails in the background.
    const std::string file = "abi_serve_not_a_dir";
    std::ofstream(file) << "x";
    const std::string out_dir = file + "/frames";
    Solver s([&](fluidray_config& c) {
        c.async = 1;
        c.out_dir = out_dir.c_str();
    });
    s.frame.step = 7;
    SECTION("from fluidray_wait") {
        REQUIRE(fluidray_execute(s.ctx, &s.frame) == FLUIDRAY_SUCCESS);
        CHECK(fluidray_wait(s.ctx) == FLUIDRAY_ERROR_IO);
        const std::string message = s.error();
        INFO(message);
        // The usual form, "<call>: [rank r: ][<stage>: ]<message>", the frame named first.
        CHECK(message.rfind("fluidray_wait: io: step 7 (background): cannot create out_dir '" +
                                out_dir + "'",
                            0) == 0);
        CHECK(s.info().last_status == FLUIDRAY_ERROR_IO);
        CHECK(s.info().frames_failed == 1);
        CHECK(s.info().last_failed_step == 7);
        CHECK(s.info().last_failed_rank == 0);
        CHECK(s.info().last_step == 7);                  // handed over successfully, failed later
        CHECK(fluidray_wait(s.ctx) == FLUIDRAY_SUCCESS); // returned once
    }
    SECTION("from the next fluidray_execute") {
        REQUIRE(fluidray_execute(s.ctx, &s.frame) == FLUIDRAY_SUCCESS);
        REQUIRE(fluidray_set_output(s.ctx, nullptr, 0, 0) == FLUIDRAY_SUCCESS);
        s.frame.step = 8;
        // While step 7 still runs, step 8 is skipped (SUCCESS); once it has failed, the next
        // execute returns its error. Bounded: 250 tries 20 ms apart (measured: 2 or 3 tries).
        fluidray_status status = FLUIDRAY_SUCCESS;
        int tries = 0;
        while (status == FLUIDRAY_SUCCESS && tries++ < 250) {
            status = fluidray_execute(s.ctx, &s.frame);
            if (status == FLUIDRAY_SUCCESS)
                std::this_thread::sleep_for(std::chrono::milliseconds(20));
        }
        std::printf("the background error came back at try %d\n", tries);
        CHECK(status == FLUIDRAY_ERROR_IO);
        CHECK(s.error().rfind("fluidray_execute: io: step 7 (background): ", 0) == 0);
        // The failure is step 7's, though step 8's call returned it (and started step 8).
        CHECK(s.info().last_failed_step == 7);
        CHECK(fluidray_wait(s.ctx) == FLUIDRAY_SUCCESS);
        CHECK(fluidray_execute(s.ctx, &s.frame) == FLUIDRAY_SUCCESS);
        CHECK(fluidray_wait(s.ctx) == FLUIDRAY_SUCCESS);
    }
    std::remove(file.c_str());
}

TEST_CASE("async: destroy waits for the frame still running", "[abi][async][issue8]") {
    for (int round = 0; round < 3; ++round) {
        Solver s([](fluidray_config& c) { c.async = 1; });
        REQUIRE(fluidray_execute(s.ctx, &s.frame) == FLUIDRAY_SUCCESS);
        s.advance();
        CHECK(fluidray_context_destroy(s.ctx) == FLUIDRAY_SUCCESS);
        s.ctx = nullptr;
    }
}
