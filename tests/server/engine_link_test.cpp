// tests/server/engine_link_test.cpp — the seam with the real in-situ engine (no MPI): a
// client's steering makes the engine re-render its cached model through EngineLink without any
// solver call, a reduced frame first, and the frames reach the client tagged with the change
// and the camera the engine used.
#include "client_helper.hpp"
#include "fluidray/generate.hpp"
#include "fluidray/insitu.hpp"
#include "server/engine_link.hpp"
#include <catch2/catch.hpp>
#include <chrono>
#include <filesystem>
#include <optional>
#include <thread>

using namespace fluidray;
using namespace fluidray::server;
using namespace fluidray::server::test;

namespace {

FrameInput dam_frame(const ParticleData& data, int64_t step) {
    FrameInput in;
    in.step = step;
    in.time = 0.5;
    in.particles = data.frame();
    return in;
}

// Frames until one reflects view_seq and is full size (reduced ones before it are collected);
// bounded in count and time.
struct Arrival {
    std::optional<Message> full;
    std::vector<Message> reduced;
};
Arrival frames_until(TestClient& c, uint64_t view_seq) {
    Arrival a;
    for (int i = 0; i < 20 && !a.full; ++i) {
        auto f = c.receive_type("frame");
        if (!f) break;
        c.send({{"type", "ready"}});
        if (f->header["view_seq"].get<uint64_t>() < view_seq) continue;
        if (f->header["reduced"].get<bool>())
            a.reduced.push_back(*f);
        else
            a.full = *f;
    }
    return a;
}

} // namespace

TEST_CASE("engine link: steering re-renders the cached model without a solver call",
          "[server]") {
    ServerConfig config;
    config.endpoint = "tcp://127.0.0.1:*";
    EngineLink link(config.view);
    FrameServer server(config, &link);
    link.attach(&server);
    InSituEngine engine(-1);
    engine.set_live(&link, 2);
    const ParticleData data = generate_dam_break(3000, 5);
    EngineSettings settings; // no output: frames are rendered because a client watches
    settings.view.width = 96;
    settings.view.height = 64;

    // Nobody watching and nothing written: nothing is rendered.
    engine.execute([&] { return dam_frame(data, 0); }, settings);
    CHECK(engine.counters().frames_rendered == 0);
    CHECK(server.stats().published == 0);

    zmq::context_t ctx;
    TestClient c(ctx, server.endpoint());
    REQUIRE(code(c.hello()) == 0);
    for (int i = 0; i < 100 && !server.watched(); ++i) // the hello is handled on the server thread
        std::this_thread::sleep_for(std::chrono::milliseconds(10));
    REQUIRE(server.watched());
    engine.execute([&] { return dam_frame(data, 10); }, settings);
    CHECK(engine.counters().frames_rendered == 1);
    const auto first = c.receive_type("frame");
    REQUIRE(first);
    c.send({{"type", "ready"}});
    CHECK(first->header["step"] == 10);
    CHECK(first->header["view_seq"] == 0);
    CHECK(first->header["width"] == 96); // the solver's view until someone steers
    CHECK(first->header["reduced"] == false);
    CHECK(first->header["timings"]["preprocess_s"].get<double>() > 0);
    CHECK(first->header["timings"]["blocked_s"].get<double>() > 0);
    const auto auto_eye = first->header["camera"]["eye"];
    CHECK(auto_eye != nlohmann::json({0, 0, 5})); // the automatic camera, not the default

    REQUIRE(code(c.request({{"type", "acquire"}})) == 0);
    const auto set = c.request({{"type", "set"},
                                {"params", {{"mode", "shadows"},
                                            {"width", 128},
                                            {"height", 80},
                                            {"color_by", "speed"},
                                            {"orbit", {30, 0}}}}});
    REQUIRE(code(set) == 0);
    // No engine call from here on: the engine's re-render thread answers the change.
    const Arrival a = frames_until(c, (*set)["view_seq"].get<uint64_t>());
    REQUIRE(a.full);
    const auto& f = *a.full;
    CHECK(f.header["mode"] == "shadows");
    CHECK(f.header["width"] == 128);
    CHECK(f.header["height"] == 80);
    CHECK(f.header["color_by"] == "speed");
    CHECK(f.header["step"] == 10);                     // the same model
    CHECK(f.header["timings"]["preprocess_s"] == 0.0); // not preprocessed again
    CHECK(f.header["timings"]["blocked_s"].is_null()); // no solver call
    CHECK(f.header["camera"]["eye"] != auto_eye);      // orbited
    CHECK(f.header["camera"]["target"] == first->header["camera"]["target"]);
    // The reduced frame went out first (the server may have replaced it by the full one
    // before sending it: newest wins), at half the size on each side.
    const auto engine_stats = link.stats();
    CHECK(engine_stats["reduced"] == 1);
    CHECK(engine_stats["rerenders"] == 2);
    for (const auto& r : a.reduced) {
        CHECK(r.header["width"] == 64);
        CHECK(r.header["height"] == 40);
    }

    // The next solver frame uses the steered view.
    engine.execute([&] { return dam_frame(data, 20); }, settings);
    const Arrival b = frames_until(c, (*set)["view_seq"].get<uint64_t>());
    REQUIRE(b.full);
    CHECK(b.full->header["step"] == 20);
    CHECK(b.full->header["width"] == 128);
    CHECK(b.full->header["mode"] == "shadows");

    // An iso change applies from the next step: no re-render for it alone.
    const auto iso = c.request({{"type", "set"}, {"params", {{"iso", 0.3}}}});
    REQUIRE(code(iso) == 0);
    const auto rerenders = link.stats()["rerenders"];
    engine.execute([&] { return dam_frame(data, 30); }, settings);
    const Arrival d = frames_until(c, (*iso)["view_seq"].get<uint64_t>());
    REQUIRE(d.full);
    CHECK(d.full->header["step"] == 30);
    CHECK(link.stats()["rerenders"] == rerenders);
    engine.set_live(nullptr);
}

TEST_CASE("engine link: a snapshot is re-rendered at once, returned with depth and written",
          "[server]") {
    ServerConfig config;
    config.endpoint = "tcp://127.0.0.1:*";
    const std::string dir = "engine_link_snapshot";
    std::filesystem::remove_all(dir);
    EngineLink link(config.view, dir);
    FrameServer server(config, &link);
    link.attach(&server);
    InSituEngine engine(-1);
    engine.set_live(&link, 1);
    const ParticleData data = generate_dam_break(2000, 3);
    EngineSettings settings;
    settings.view.width = 48;
    settings.view.height = 32;
    settings.keep_image = true;
    engine.execute([&] { return dam_frame(data, 7); }, settings);

    zmq::context_t ctx;
    TestClient c(ctx, server.endpoint());
    REQUIRE(code(c.hello()) == 0);
    REQUIRE(c.receive_type("frame"));
    REQUIRE(code(c.request({{"type", "acquire"}})) == 0);
    REQUIRE(code(c.request({{"type", "snapshot"}})) == 0);
    c.send({{"type", "ready"}});
    const auto snap = c.receive_type("snapshot");
    REQUIRE(snap);
    CHECK(snap->header["encoding"] == "png");
    CHECK(snap->header["depth"] == "float32");
    REQUIRE(snap->parts.size() == 2);
    CHECK(snap->parts[1].size() == 48u * 32u * sizeof(float));
    engine.set_live(nullptr);
    CHECK(link.stats()["snapshots_written"] == 1);
    CHECK(std::filesystem::exists(dir + "/snapshots/snapshot_000007_0.png"));
    CHECK(std::filesystem::exists(dir + "/snapshots/snapshot_000007_0.exr"));
}

// Issue 13's round trip through steering: automatic camera, then an explicit one with another
// field of view, then "camera=auto" again must give the first automatic image byte for byte.
TEST_CASE("engine link: camera auto -> manual -> auto gives the first image again", "[server]") {
    ServerConfig config;
    config.endpoint = "tcp://127.0.0.1:*";
    config.view.encoding = Encoding::Raw;
    EngineLink link(config.view);
    FrameServer server(config, &link);
    link.attach(&server);
    InSituEngine engine(-1);
    engine.set_live(&link, 1); // no reduced frames: each change gives one frame
    const ParticleData data = generate_dam_break(2000, 7);
    EngineSettings settings;
    settings.view.width = 64;
    settings.view.height = 48;
    settings.keep_image = true;
    engine.execute([&] { return dam_frame(data, 0); }, settings);

    zmq::context_t ctx;
    TestClient c(ctx, server.endpoint());
    REQUIRE(code(c.hello()) == 0);
    const auto first = c.receive_type("frame");
    REQUIRE(first);
    REQUIRE(first->parts.size() == 1);
    c.send({{"type", "ready"}});
    REQUIRE(code(c.request({{"type", "acquire"}})) == 0);

    // One steered change, re-rendered by the engine on its own; returns the frame it produced.
    auto steer = [&](nlohmann::json params) {
        const auto set = c.request({{"type", "set"}, {"params", std::move(params)}});
        REQUIRE(code(set) == 0);
        const Arrival a = frames_until(c, (*set)["view_seq"].get<uint64_t>());
        REQUIRE(a.full);
        REQUIRE(a.reduced.empty());
        REQUIRE(a.full->parts.size() == 1);
        return *a.full;
    };
    const Message manual = steer({{"camera.fov", 23}});
    CHECK(manual.header["camera"]["fov"] == 23.0);
    const bool manual_differs = manual.parts[0] != first->parts[0]; // not printed: binary
    CHECK(manual_differs);
    const Message back = steer({{"camera", "auto"}});
    CHECK(back.header["camera"] == first->header["camera"]);
    const bool same_image = back.parts[0] == first->parts[0];
    CHECK(same_image);
    engine.set_live(nullptr);
}
