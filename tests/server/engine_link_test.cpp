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
