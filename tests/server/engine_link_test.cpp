// tests/server/engine_link_test.cpp — the seam with the real in-situ engine (no MPI): a
// client's steering reaches InSituEngine::render_again through EngineLink, and the frame it
// publishes reaches the client tagged with the change and the camera the engine used.
#include "client_helper.hpp"
#include "fluidray/generate.hpp"
#include "fluidray/insitu.hpp"
#include "server/engine_link.hpp"
#include <catch2/catch.hpp>

using namespace fluidray;
using namespace fluidray::server;
using namespace fluidray::server::test;

TEST_CASE("engine link: steering re-renders the cached model and the frame says so",
          "[server]") {
    ServerConfig config;
    config.endpoint = "tcp://127.0.0.1:*";
    config.view.width = 96;
    config.view.height = 64;
    EngineLink link(config.view);
    FrameServer server(config, &link);
    link.attach(&server);

    InSituEngine engine(-1);
    engine.set_sink(link.sink());
    const ParticleData data = generate_dam_break(3000, 5);
    link.set_attributes({"speed"});
    EngineSettings settings;
    auto next = link.next_view();
    CHECK(next.changed);
    settings.view = next.view;
    engine.execute(
        [&] {
            FrameInput in;
            in.step = 10;
            in.time = 0.5;
            in.particles = data.frame();
            return in;
        },
        settings);
    CHECK(server.stats().published == 1);
    CHECK(!link.next_view().changed); // nothing steered yet

    zmq::context_t ctx;
    TestClient c(ctx, server.endpoint());
    REQUIRE(code(c.hello()) == 0);
    const auto first = c.receive_type("frame");
    REQUIRE(first);
    CHECK(first->header["step"] == 10);
    CHECK(first->header["view_seq"] == 0);
    CHECK(first->header["timings"]["preprocess_s"].get<double>() > 0);
    const auto auto_eye = first->header["camera"]["eye"];
    CHECK(auto_eye != nlohmann::json({0, 0, 5})); // the automatic camera, not the default

    REQUIRE(code(c.request({{"type", "acquire"}})) == 0);
    const auto set = c.request({{"type", "set"},
                                {"params", {{"mode", "shadows"},
                                            {"width", 128},
                                            {"color_by", "speed"},
                                            {"orbit", {30, 0}}}}});
    REQUIRE(code(set) == 0);
    c.send({{"type", "ready"}});

    // The engine's driver, between solver steps: re-render when the view changed.
    next = link.next_view();
    REQUIRE(next.changed);
    CHECK(next.view.mode == RenderMode::Shadows);
    CHECK(!next.view.camera_auto); // orbit made it explicit, from the frame's camera
    engine.render_again(next.view, settings);
    const auto f = c.receive_type("frame");
    REQUIRE(f);
    CHECK(f->header["view_seq"] == (*set)["view_seq"]);
    CHECK(f->header["mode"] == "shadows");
    CHECK(f->header["width"] == 128);
    CHECK(f->header["color_by"] == "speed");
    CHECK(f->header["step"] == 10);                        // the same model
    CHECK(f->header["timings"]["preprocess_s"] == 0.0);    // not preprocessed again
    CHECK(f->header["camera"]["eye"] != auto_eye);         // orbited
    CHECK(f->header["camera"]["target"] == first->header["camera"]["target"]);
}

// Issue 13's round trip through steering: automatic camera, then an explicit one with another
// field of view, then "camera=auto" again must give the first automatic image byte for byte.
TEST_CASE("engine link: camera auto -> manual -> auto gives the first image again", "[server]") {
    ServerConfig config;
    config.endpoint = "tcp://127.0.0.1:*";
    config.view.width = 64;
    config.view.height = 48;
    config.view.encoding = Encoding::Raw;
    EngineLink link(config.view);
    FrameServer server(config, &link);
    link.attach(&server);

    InSituEngine engine(-1);
    engine.set_sink(link.sink());
    const ParticleData data = generate_dam_break(2000, 7);
    EngineSettings settings;
    settings.view = link.next_view().view;
    engine.execute(
        [&] {
            FrameInput in;
            in.particles = data.frame();
            return in;
        },
        settings);

    zmq::context_t ctx;
    TestClient c(ctx, server.endpoint());
    REQUIRE(code(c.hello()) == 0);
    const auto first = c.receive_type("frame");
    REQUIRE(first);
    REQUIRE(first->parts.size() == 1);
    REQUIRE(code(c.request({{"type", "acquire"}})) == 0);

    // One steered change, re-rendered between "solver steps"; returns the frame it produced.
    auto steer = [&](nlohmann::json params) {
        REQUIRE(code(c.request({{"type", "set"}, {"params", std::move(params)}})) == 0);
        c.send({{"type", "ready"}});
        const auto next = link.next_view();
        REQUIRE(next.changed);
        engine.render_again(next.view, settings);
        const auto f = c.receive_type("frame");
        REQUIRE(f);
        REQUIRE(f->parts.size() == 1);
        return *f;
    };
    const Message manual = steer({{"camera.fov", 23}});
    CHECK(manual.header["camera"]["fov"] == 23.0);
    const bool manual_differs = manual.parts[0] != first->parts[0]; // not printed: binary
    CHECK(manual_differs);
    const Message back = steer({{"camera", "auto"}});
    CHECK(back.header["camera"] == first->header["camera"]);
    const bool same_image = back.parts[0] == first->parts[0];
    CHECK(same_image);
}
