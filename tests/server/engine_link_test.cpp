// tests/server/engine_link_test.cpp — the seam with the real in-situ engine (no MPI): a
// client's steering makes the engine re-render its cached model through EngineLink without any
// solver call, a reduced frame first, and the frames reach the client tagged with the change
// and the camera the engine used.
#include "client_helper.hpp"
#include "fluidray/generate.hpp"
#include "fluidray/io.hpp"
#include "fluidray/insitu.hpp"
#include "server/engine_link.hpp"
#include <catch2/catch.hpp>
#include <cmath>
#include <cstring>
#include <set>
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

namespace {

// Messages until one of `type` (frames before it are answered with ready and collected);
// bounded in count and time.
std::optional<Message> until_type(TestClient& c, const std::string& type,
                                  std::vector<Message>* frames = nullptr) {
    for (int i = 0; i < 40; ++i) {
        auto m = c.receive(10000); // generous: a loaded machine renders slowly, never this slowly
        if (!m) return std::nullopt;
        const std::string t = m->header.value("type", "");
        if (t == "frame") {
            c.send({{"type", "ready"}});
            if (frames) frames->push_back(*m);
        }
        if (t == type) return m;
    }
    return std::nullopt;
}

// A dam break with a second attribute, "height" (the particle's y), beside "speed".
ParticleData two_attribute_dam(std::size_t n, uint64_t seed) {
    ParticleData d = generate_dam_break(n, seed);
    std::vector<double> y(d.count());
    for (std::size_t i = 0; i < y.size(); ++i) y[i] = d.position[3 * i + 1];
    d.attribute_names.push_back("height");
    d.attributes.push_back(std::move(y));
    return d;
}

} // namespace

// Issue 19, defect 1: a client written from docs/PROTOCOL.md steered (raw, then png with an
// orbit) while the solver was paused and asked for a snapshot; it got the reduced frame without
// depth. The snapshot is the full frame the renderer makes for it, with depth.
TEST_CASE("engine link: a snapshot after steering is the full steered frame with depth",
          "[server]") {
    ServerConfig config;
    config.endpoint = "tcp://127.0.0.1:*";
    const std::string dir = "engine_link_steered_snapshot";
    std::filesystem::remove_all(dir);
    EngineLink link(config.view, dir);
    FrameServer server(config, &link);
    link.attach(&server);
    InSituEngine engine(-1);
    engine.set_live(&link, 2); // reduced frames first, as in the report
    const ParticleData data = generate_dam_break(3000, 11);
    EngineSettings settings;
    settings.view.width = 96;
    settings.view.height = 64;

    zmq::context_t ctx;
    TestClient c(ctx, server.endpoint());
    REQUIRE(code(c.hello()) == 0);
    for (int i = 0; i < 100 && !server.watched(); ++i)
        std::this_thread::sleep_for(std::chrono::milliseconds(10));
    REQUIRE(server.watched());
    engine.execute([&] { return dam_frame(data, 40); }, settings); // then the solver "pauses"
    const auto first = until_type(c, "frame");
    REQUIRE(first);
    const int64_t calls = engine.counters().execute_calls;

    REQUIRE(code(c.request({{"type", "acquire"}})) == 0);
    const auto set1 = c.request(
        {{"type", "set"}, {"params", {{"width", 320}, {"height", 180}, {"encoding", "raw"}}}});
    REQUIRE(code(set1) == 0);
    const auto set2 = c.request({{"type", "set"},
                                 {"params", {{"encoding", "png"},
                                             {"orbit", {40, 10}},
                                             {"mode", "shadows"}}}});
    REQUIRE(code(set2) == 0);
    const auto snap_reply = c.request({{"type", "snapshot"}});
    REQUIRE(code(snap_reply) == 0);
    CHECK((*snap_reply)["renders"] == true);
    std::vector<Message> frames;
    const auto snap = until_type(c, "snapshot", &frames);
    REQUIRE(snap);
    const auto& h = snap->header;
    CHECK(h["view_seq"].get<uint64_t>() >= (*set2)["view_seq"].get<uint64_t>());
    CHECK(h["reduced"] == false);
    CHECK(h["width"] == 320);
    CHECK(h["height"] == 180);
    CHECK(h["mode"] == "shadows");
    CHECK(h["camera_auto"] == false);
    CHECK(h["camera"]["eye"] != first->header["camera"]["eye"]); // orbited
    CHECK(h["camera"]["target"] == first->header["camera"]["target"]);
    CHECK(h["step"] == 40);
    CHECK(engine.counters().execute_calls == calls); // no solver call made it
    REQUIRE(h["depth"] == "float32");
    REQUIRE(snap->parts.size() == 2);
    const std::size_t pixels = 320u * 180u;
    REQUIRE(snap->parts[1].size() == pixels * sizeof(float));
    std::vector<float> depth(pixels);
    std::memcpy(depth.data(), snap->parts[1].data(), snap->parts[1].size());
    int w = 0, hh = 0;
    const auto rgba = decode_png(std::vector<uint8_t>(snap->parts[0].begin(), snap->parts[0].end()),
                                 w, hh);
    REQUIRE((w == 320 && hh == 180));
    // The renderer's alpha is 255 everywhere (docs/RENDER.md): a miss is the background colour.
    // Depth is +inf exactly on the pixels of one colour (the background), finite on the rest.
    std::set<uint32_t> miss_colours;
    std::size_t hits = 0, finite_on_background = 0;
    auto colour = [&](std::size_t i) {
        uint32_t v;
        std::memcpy(&v, &rgba[4 * i], 4);
        return v;
    };
    for (std::size_t i = 0; i < pixels; ++i) {
        if (std::isinf(depth[i]) && depth[i] > 0) miss_colours.insert(colour(i));
        else if (std::isfinite(depth[i]) && depth[i] > 0) ++hits;
    }
    REQUIRE(miss_colours.size() == 1);
    for (std::size_t i = 0; i < pixels; ++i)
        if (std::isfinite(depth[i]) && colour(i) == *miss_colours.begin()) ++finite_on_background;
    CHECK(finite_on_background == 0);
    // Measured: the fluid covers ~30 % of this view; some of it and some background.
    CHECK(hits > pixels / 20);
    CHECK(hits < pixels);
    // Rank 0 wrote it losslessly; the EXR holds exactly the depth part.
    engine.set_live(nullptr);
    CHECK(link.stats()["snapshots_written"] == 1);
    char name[96];
    std::snprintf(name, sizeof name, "/snapshots/snapshot_000040_%llu",
                  static_cast<unsigned long long>(h["view_seq"].get<uint64_t>()));
    const Image exr = read_depth(dir + name + ".exr");
    REQUIRE(exr.depth.size() == pixels);
    CHECK(std::memcmp(exr.depth.data(), depth.data(), pixels * sizeof(float)) == 0);
    CHECK(std::filesystem::exists(dir + name + ".png"));
}

// Issue 19, defect 3: the model keeps every attribute the solver passed, so a switch of
// color_by re-renders coloured at once, without a solver step.
TEST_CASE("engine link: switching color_by re-renders coloured without a solver step",
          "[server]") {
    ServerConfig config;
    config.endpoint = "tcp://127.0.0.1:*";
    config.view.encoding = Encoding::Raw;
    EngineLink link(config.view);
    FrameServer server(config, &link);
    link.attach(&server);
    InSituEngine engine(-1);
    engine.set_live(&link, 1); // one full frame per change
    const ParticleData data = two_attribute_dam(3000, 13);
    EngineSettings settings;
    settings.view.width = 80;
    settings.view.height = 60;
    settings.view.color_by = "speed";
    settings.keep_image = true;

    zmq::context_t ctx;
    TestClient c(ctx, server.endpoint());
    REQUIRE(code(c.hello()) == 0);
    for (int i = 0; i < 100 && !server.watched(); ++i)
        std::this_thread::sleep_for(std::chrono::milliseconds(10));
    engine.execute([&] { return dam_frame(data, 5); }, settings);
    const auto by_speed = until_type(c, "frame");
    REQUIRE(by_speed);
    REQUIRE(by_speed->header["color_by"] == "speed");
    REQUIRE(code(c.request({{"type", "acquire"}})) == 0);
    const int64_t calls = engine.counters().execute_calls;

    auto steer = [&](const std::string& attribute) {
        const auto set = c.request({{"type", "set"}, {"params", {{"color_by", attribute}}}});
        REQUIRE(code(set) == 0);
        const Arrival a = frames_until(c, (*set)["view_seq"].get<uint64_t>());
        REQUIRE(a.full);
        REQUIRE(a.full->parts.size() == 1);
        return *a.full;
    };
    const Message by_height = steer("height");
    const Message plain = steer("none");
    CHECK(engine.counters().execute_calls == calls); // re-renders only
    CHECK(by_height.header["step"] == 5);
    CHECK(by_height.header["color_by"] == "height");
    const bool height_differs_from_speed = by_height.parts[0] != by_speed->parts[0];
    const bool height_differs_from_plain = by_height.parts[0] != plain.parts[0];
    CHECK(height_differs_from_speed);
    CHECK(height_differs_from_plain); // coloured, not the uniform surface colour

    // The re-render equals the frame the solver's next step makes with the model built for
    // "height" from the same particles.
    const Message again = steer("height");
    const bool cached_alike = again.parts[0] == by_height.parts[0];
    CHECK(cached_alike);
    engine.execute([&] { return dam_frame(data, 6); }, settings);
    const Arrival solver = frames_until(c, again.header["view_seq"].get<uint64_t>());
    REQUIRE(solver.full);
    CHECK(solver.full->header["step"] == 6);
    CHECK(solver.full->header["color_by"] == "height");
    const bool same_as_rebuilt = solver.full->parts[0] == by_height.parts[0];
    CHECK(same_as_rebuilt);
    engine.set_live(nullptr);
}

// A frame of a solver step started before a steering change (its view older than a re-render
// already shown) is never sent, and the engine link counts it (stats: engine.stale_dropped).
TEST_CASE("engine link: a stale frame is dropped and counted, view_seq never goes back",
          "[server]") {
    ServerConfig config;
    config.endpoint = "tcp://127.0.0.1:*";
    config.view.encoding = Encoding::Raw;
    EngineLink link(config.view);
    FrameServer server(config, &link);
    link.attach(&server);
    zmq::context_t ctx;
    TestClient c(ctx, server.endpoint());
    REQUIRE(code(c.hello()) == 0);
    for (int i = 0; i < 100 && !server.watched(); ++i)
        std::this_thread::sleep_for(std::chrono::milliseconds(10));
    REQUIRE(server.watched());
    Image img;
    img.width = 16;
    img.height = 16;
    img.rgba.assign(4 * 16 * 16, 200);
    const std::string stats_json = "{}";
    auto publish = [&](uint64_t tag, bool rerender, int64_t step) {
        PublishedFrame p;
        p.step = step;
        p.rerender = rerender;
        p.view_tag = tag;
        p.image = &img;
        p.stats_json = &stats_json;
        link.publish(p);
    };
    // The solver's step 1 starts with the initial view (view_seq 0)...
    const LiveView::Choice old = link.frame_view(ViewSettings{}, 0.2);
    REQUIRE(code(c.request({{"type", "acquire"}})) == 0);
    const auto set = c.request({{"type", "set"}, {"params", {{"mode", "ao"}}}});
    REQUIRE(code(set) == 0);
    const uint64_t seq = (*set)["view_seq"].get<uint64_t>();
    // ... the change is re-rendered and shown before step 1 is done ...
    const LiveView::Choice rerender = link.wait_rerender(5.0);
    REQUIRE(rerender.due);
    publish(rerender.tag, true, 0);
    const auto shown = until_type(c, "frame");
    REQUIRE(shown);
    CHECK(shown->header["view_seq"] == seq);
    // ... so step 1, rendered with the old view, is dropped, counted, and a re-render of its
    // model with the current view is asked for instead.
    publish(old.tag, false, 1);
    CHECK(link.stats()["stale_dropped"] == 1);
    CHECK(link.rerender_due());
    CHECK(!c.receive(300)); // nothing went out
    const auto stats = c.request({{"type", "stats"}});
    REQUIRE(code(stats) == 0);
    CHECK((*stats)["engine"]["stale_dropped"] == 1);
    // The next step, started after the change, is shown.
    const LiveView::Choice now = link.frame_view(ViewSettings{}, 0.2);
    publish(now.tag, false, 2);
    const auto next = until_type(c, "frame");
    REQUIRE(next);
    CHECK(next->header["step"] == 2);
    CHECK(next->header["view_seq"] == seq);
    CHECK(link.stats()["stale_dropped"] == 1);
}
