// tests/server/test_frames.cpp — frames and steering through a real FrameServer on loopback
// with the fake target: late joiners, watchers and a steerer, credit and newest-wins, a stalled
// client, the lease, snapshots, solver commands, list and stats.
#include "client_helper.hpp"
#include "fake_target.hpp"
#include "server/frame_server.hpp"
#include <catch2/catch.hpp>
#include <fstream>
#include <thread>
#include <unistd.h>

using namespace fluidray;
using namespace fluidray::server;
using namespace fluidray::server::test;
using nlohmann::json;

namespace {

ServerConfig loopback_config() {
    ServerConfig c;
    c.endpoint = "tcp://127.0.0.1:*";
    c.view.width = 64;
    c.view.height = 48;
    c.solver_parameters = {{"inflow", 0.0, 2.0, 1.0, "inlet speed, m/s"}};
    return c;
}

// Waits (bounded) until `done` holds; the server thread works meanwhile.
template <class F> bool eventually(F done, int tries = 1000) {
    for (int i = 0; i < tries; ++i) {
        if (done()) return true;
        std::this_thread::sleep_for(std::chrono::milliseconds(10));
    }
    return done();
}

} // namespace

TEST_CASE("frames: a late joiner gets the newest frame at once", "[server]") {
    const ServerConfig config = loopback_config();
    FakeTarget target(config.view);
    FrameServer server(config, &target);
    CHECK(server.endpoint().rfind("tcp://127.0.0.1:", 0) == 0);
    CHECK(!server.watched());
    server.publish(target.render(1));
    server.publish(target.render(2)); // replaces step 1 (nobody took it) or follows it
    REQUIRE(eventually([&] { return server.stats().published == 2; }));

    zmq::context_t ctx;
    TestClient late(ctx, server.endpoint());
    const auto welcome = late.hello();
    REQUIRE(code(welcome) == 0);
    CHECK((*welcome)["protocol"] == kProtocolVersion);
    CHECK(server.watched());
    const auto frame = late.receive_type("frame");
    REQUIRE(frame);
    CHECK(frame->header["step"] == 2);
    CHECK(frame->header["dropped"] == 0);
    CHECK(frame->header["width"] == 64);
    CHECK(frame->header["encoding"] == "jpeg");
    for (const char* key : {"protocol", "frame_id", "step", "time", "view_seq", "camera", "mode",
                            "width", "height", "encoding", "quality", "bytes", "timings"})
        CHECK(frame->header.contains(key));
    for (const char* key : {"preprocess_s", "render_s", "encode_s"})
        CHECK(frame->header["timings"].contains(key));
    REQUIRE(frame->parts.size() == 1);
    CHECK(frame->parts[0].size() == frame->header["bytes"].get<std::size_t>());
}

TEST_CASE("frames: two watchers and a steerer; a change shows in the next frame", "[server]") {
    const ServerConfig config = loopback_config();
    FakeTarget target(config.view);
    FrameServer server(config, &target);
    zmq::context_t ctx;
    TestClient steer(ctx, server.endpoint()), w1(ctx, server.endpoint()),
        w2(ctx, server.endpoint());
    for (TestClient* c : {&steer, &w1, &w2}) REQUIRE(code(c->hello()) == 0);
    REQUIRE(code(steer.request({{"type", "acquire"}})) == 0);
    const auto set = steer.request(
        {{"type", "set"},
         {"params", {{"mode", "ao"}, {"width", 80}, {"camera.fov", 60}, {"encoding", "png"}}}});
    REQUIRE(code(set) == 0);
    const uint64_t seq = (*set)["view_seq"];
    CHECK(seq == 1);
    CHECK(server.view().mode == RenderMode::AO);

    server.publish(target.render(7));
    ViewState expected = server.view();
    expected.camera.fov_deg = 60;
    const auto colour = fake_colour(expected);
    for (TestClient* c : {&steer, &w1, &w2}) {
        const auto f = c->receive_type("frame");
        REQUIRE(f);
        CHECK(f->header["view_seq"] == seq);
        CHECK(f->header["mode"] == "ao");
        CHECK(f->header["width"] == 80);
        CHECK(f->header["camera"]["fov"] == 60.0);
        CHECK(f->header["encoding"] == "png");
        int w = 0, h = 0;
        const auto rgba = decode_png(std::vector<uint8_t>(f->parts[0].begin(), f->parts[0].end()),
                                     w, h);
        CHECK((w == 80 && h == 48));
        CHECK(rgba[0] == colour[0]); // the pixels carry the mode
        CHECK(rgba[2] == colour[2]); // and the field of view
    }
    // Watchers may not steer.
    CHECK(code(w1.request({{"type", "set"}, {"params", {{"mode", "opaque"}}}})) ==
          static_cast<int>(ErrorCode::NotSteerer));
    CHECK(server.view().mode == RenderMode::AO);
}

TEST_CASE("frames: one frame in flight per client, newest wins, a stalled client costs nothing",
          "[server]") {
    const ServerConfig config = loopback_config();
    FakeTarget target(config.view);
    FrameServer server(config, &target);
    zmq::context_t ctx;
    TestClient stalled(ctx, server.endpoint()), reader(ctx, server.endpoint());
    REQUIRE(code(stalled.hello()) == 0);
    REQUIRE(code(reader.hello()) == 0);

    // The reader takes every frame and asks for the next; the stalled client never does.
    const int frames = 200;
    int received = 0;
    for (int i = 1; i <= frames; ++i) {
        server.publish(target.render(i));
        const auto f = reader.receive_type("frame");
        if (!f) break;
        received += f->header["step"] == i;
        reader.send({{"type", "ready"}});
    }
    CHECK(received == frames);
    // Every publish was taken: none was held back by the stalled client.
    REQUIRE(eventually([&] { return server.stats().published == frames; }));

    // The stalled client got its one credit's worth (the first frame) and nothing queued
    // behind it; once it asks, it gets the newest frame only, with the count it missed.
    const auto first = stalled.receive_type("frame");
    REQUIRE(first);
    CHECK(first->header["step"] == 1);
    CHECK(!stalled.receive_type("frame", 200));
    stalled.send({{"type", "ready"}});
    const auto newest = stalled.receive_type("frame");
    REQUIRE(newest);
    CHECK(newest->header["step"] == frames);
    CHECK(newest->header["dropped"] == frames - 2);
    CHECK(!stalled.receive_type("frame", 200));
    // The counters follow the send on the server thread: wait (bounded) for them.
    CHECK(eventually([&] { return server.stats().frames_sent == uint64_t(frames) + 2; }));
    CHECK(server.stats().frames_dropped == uint64_t(frames) - 2);
}

TEST_CASE("frames: a burst of publishes never waits and is counted", "[server]") {
    const ServerConfig config = loopback_config();
    FakeTarget target(config.view);
    FrameServer server(config, &target);
    zmq::context_t ctx;
    TestClient watcher(ctx, server.endpoint());
    REQUIRE(code(watcher.hello()) == 0);
    const Frame f = target.render(1);
    for (int i = 0; i < 1000; ++i) server.publish(f);
    REQUIRE(eventually([&] { return server.stats().published == 1000; }));
    // The watcher (credit 1, never ready) gets exactly one frame; the rest was replaced in
    // the mailbox or dropped for it, never queued.
    REQUIRE(watcher.receive_type("frame"));
    CHECK(!watcher.receive_type("frame", 200));
    CHECK(eventually([&] { return server.stats().frames_sent == 1; }));
    CHECK(server.stats().rejected == 0);
    Frame bad = target.render(2);
    bad.rgba.pop_back();
    server.publish(std::move(bad));
    CHECK(server.stats().rejected == 1);
}

TEST_CASE("frames: the steering lease — one holder, refusal, release on bye and timeout",
          "[server]") {
    ServerConfig config = loopback_config();
    FakeTarget target(config.view);
    config.client_timeout_s = 1.0; // long enough for a loaded machine between requests
    FrameServer server(config, &target);
    zmq::context_t ctx;
    TestClient a(ctx, server.endpoint()), b(ctx, server.endpoint());
    REQUIRE(code(a.hello()) == 0);
    REQUIRE(code(b.hello()) == 0);
    REQUIRE(code(a.request({{"type", "acquire"}})) == 0);
    CHECK(code(a.request({{"type", "acquire"}})) == 0); // holding it again is fine
    const auto refused = b.request({{"type", "acquire"}});
    CHECK(code(refused) == static_cast<int>(ErrorCode::LeaseTaken));
    CHECK_THAT((*refused)["message"].get<std::string>(), Catch::Contains("client 1"));
    CHECK(code(b.request({{"type", "set"}, {"params", {{"width", 100}}}})) ==
          static_cast<int>(ErrorCode::NotSteerer));
    REQUIRE(code(a.request({{"type", "bye"}})) == 0);
    REQUIRE(code(b.request({{"type", "acquire"}})) == 0);
    CHECK(server.stats().lease_held);

    // b goes silent: after the timeout it is forgotten and the lease is free again.
    REQUIRE(eventually([&] { return server.stats().clients == 0; }));
    CHECK(!server.stats().lease_held);
    TestClient c(ctx, server.endpoint());
    REQUIRE(code(c.hello()) == 0);
    CHECK(code(c.request({{"type", "acquire"}})) == 0);
}

TEST_CASE("frames: a forgotten client is told to say hello again and then resumes", "[server]") {
    ServerConfig config = loopback_config();
    FakeTarget target(config.view);
    config.client_timeout_s = 1.0; // long enough for a loaded machine between requests
    FrameServer server(config, &target);
    server.publish(target.render(5));
    zmq::context_t ctx;
    TestClient c(ctx, server.endpoint());
    REQUIRE(code(c.hello()) == 0);
    REQUIRE(c.receive_type("frame"));
    REQUIRE(eventually([&] { return server.stats().clients == 0; }));
    CHECK(code(c.request({{"type", "ping"}})) == static_cast<int>(ErrorCode::HelloFirst));
    REQUIRE(code(c.hello()) == 0);
    const auto again = c.receive_type("frame");
    REQUIRE(again);
    CHECK(again->header["step"] == 5);

    // A new socket (a client restarted) is a new client with the same service.
    TestClient restarted(ctx, server.endpoint());
    REQUIRE(code(restarted.hello()) == 0);
    CHECK(restarted.receive_type("frame"));
}

TEST_CASE("frames: snapshot, pause and resume, list and stats", "[server]") {
    const ServerConfig config = loopback_config();
    FakeTarget target(config.view);
    FrameServer server(config, &target);
    zmq::context_t ctx;
    TestClient c(ctx, server.endpoint());
    REQUIRE(code(c.hello()) == 0);
    REQUIRE(code(c.request({{"type", "acquire"}})) == 0);
    REQUIRE(code(c.request({{"type", "pause_view"}})) == 0);
    CHECK(target.paused());
    REQUIRE(code(c.request({{"type", "resume_view"}})) == 0);
    CHECK(!target.paused());

    server.publish(target.render(3));
    REQUIRE(c.receive_type("frame"));
    const auto snap = c.request({{"type", "snapshot"}});
    REQUIRE(code(snap) == 0);
    const auto s = c.receive_type("snapshot");
    REQUIRE(s);
    CHECK(s->header["encoding"] == "png");
    CHECK(s->header["depth"] == "float32");
    REQUIRE(s->parts.size() == 2);
    CHECK(s->parts[1].size() == 64u * 48u * sizeof(float));
    float d;
    std::memcpy(&d, s->parts[1].data(), sizeof d);
    CHECK(d == 2.5f);

    const auto list = c.request({{"type", "list"}});
    REQUIRE(code(list) == 0);
    CHECK((*list)["attributes"] == json({"speed", "kind"}));
    CHECK((*list)["params"].size() == 16);
    CHECK((*list)["solver_parameters"][0]["name"] == "inflow");

    const auto stats = c.request({{"type", "stats"}});
    REQUIRE(code(stats) == 0);
    CHECK((*stats)["frames_sent"] == 1);
    CHECK((*stats)["clients"].size() == 1);
    CHECK((*stats)["engine"]["applied"] == 3);
}

TEST_CASE("frames: solver commands are validated and queued in order", "[server]") {
    ServerConfig config = loopback_config();
    FakeTarget target(config.view);
    config.solver_queue_capacity = 3;
    FrameServer server(config, &target);
    zmq::context_t ctx;
    TestClient c(ctx, server.endpoint()), watcher(ctx, server.endpoint());
    REQUIRE(code(c.hello()) == 0);
    REQUIRE(code(watcher.hello()) == 0);
    CHECK(code(watcher.request({{"type", "solver"}, {"command", "stop"}})) ==
          static_cast<int>(ErrorCode::NotSteerer));
    REQUIRE(code(c.request({{"type", "acquire"}})) == 0);
    CHECK(code(c.request({{"type", "solver"}, {"command", "pause"}})) == 0);
    CHECK(code(c.request(
              {{"type", "solver"}, {"command", "set"}, {"name", "inflow"}, {"value", 1.5}})) == 0);
    CHECK(code(c.request({{"type", "solver"},
                          {"command", "set"},
                          {"name", "inflow"},
                          {"value", 9}})) == static_cast<int>(ErrorCode::InvalidValue));
    CHECK(code(c.request({{"type", "solver"},
                          {"command", "set"},
                          {"name", "viscosity"},
                          {"value", 1}})) == static_cast<int>(ErrorCode::InvalidValue));
    CHECK(code(c.request({{"type", "solver"}, {"command", "set"}, {"name", "inflow"}})) ==
          static_cast<int>(ErrorCode::BadRequest));
    CHECK(code(c.request({{"type", "solver"}, {"command", "explode"}})) ==
          static_cast<int>(ErrorCode::InvalidValue));
    CHECK(code(c.request({{"type", "solver"}, {"command", "resume"}})) == 0);
    CHECK(code(c.request({{"type", "solver"}, {"command", "stop"}})) ==
          static_cast<int>(ErrorCode::QueueFull));

    auto a = server.next_solver_command();
    auto b = server.next_solver_command();
    auto d = server.next_solver_command();
    REQUIRE((a && b && d));
    CHECK(a->kind == SolverCommand::Kind::Pause);
    CHECK((b->kind == SolverCommand::Kind::Set && b->name == "inflow" && b->value == 1.5));
    CHECK(d->kind == SolverCommand::Kind::Resume);
    CHECK(a->seq < b->seq);
    CHECK(!server.next_solver_command());
    server.declare_solver_parameter({"inflow", 0.0, 2.0, 1.5, "inflow speed, m/s"});
    server.declare_solver_parameter({"viscosity", 0.0, 1.0, 0.1, "alpha"}); // added later
    const auto list = c.request({{"type", "list"}});
    REQUIRE((*list)["solver_parameters"].size() == 2);
    CHECK((*list)["solver_parameters"][0]["value"] == 1.5);
    CHECK((*list)["solver_parameters"][1]["name"] == "viscosity");
    CHECK(code(c.request({{"type", "solver"},
                          {"command", "set"},
                          {"name", "viscosity"},
                          {"value", 0.5}})) == 0); // now it exists
}

TEST_CASE("frames: a pause ends when the client that paused leaves", "[server]") {
    ServerConfig config = loopback_config();
    config.heartbeat_s = 0.05;
    config.client_timeout_s = 0.3;
    FakeTarget target(config.view);
    FrameServer server(config, &target);
    zmq::context_t ctx;
    {
        TestClient c(ctx, server.endpoint());
        REQUIRE(code(c.hello()) == 0);
        REQUIRE(code(c.request({{"type", "acquire"}})) == 0);
        REQUIRE(code(c.request({{"type", "solver"}, {"command", "pause"}})) == 0);
        REQUIRE(code(c.request({{"type", "bye"}})) == 0);
    }
    std::optional<SolverCommand> pause, resume;
    for (int i = 0; i < 200 && !resume; ++i) { // bounded: 2 s
        if (auto cmd = server.next_solver_command())
            (pause ? resume : pause) = cmd;
        else
            std::this_thread::sleep_for(std::chrono::milliseconds(10));
    }
    REQUIRE(pause);
    REQUIRE(resume);
    CHECK(pause->kind == SolverCommand::Kind::Pause);
    CHECK(resume->kind == SolverCommand::Kind::Resume);
    CHECK(resume->seq > pause->seq);

    // A client that goes silent (a crash) ends its pause when it times out.
    TestClient silent(ctx, server.endpoint());
    REQUIRE(code(silent.hello()) == 0);
    REQUIRE(code(silent.request({{"type", "acquire"}})) == 0);
    REQUIRE(code(silent.request({{"type", "solver"}, {"command", "pause"}})) == 0);
    std::optional<SolverCommand> last;
    int received = 0;
    for (int i = 0; i < 300 && received < 2; ++i) { // bounded: 3 s against a 0.3 s timeout
        if (auto cmd = server.next_solver_command()) {
            last = cmd;
            ++received;
        } else {
            std::this_thread::sleep_for(std::chrono::milliseconds(10));
        }
    }
    REQUIRE(received == 2);
    CHECK(last->kind == SolverCommand::Kind::Resume);
}

namespace {

// Resident memory of this process in bytes (/proc/self/statm), 0 if unreadable.
std::size_t resident_bytes() {
    std::ifstream f("/proc/self/statm");
    std::size_t pages = 0, resident = 0;
    if (!(f >> pages >> resident)) return 0;
    return resident * static_cast<std::size_t>(::sysconf(_SC_PAGESIZE));
}

} // namespace

TEST_CASE("frames: a 1000-frame soak with a stalled client holds memory flat", "[server]") {
    ServerConfig config = loopback_config();
    config.view.width = 320;
    config.view.height = 240;
    config.client_timeout_s = 600; // the stalled client stays silent for the whole soak
    FakeTarget target(config.view);
    FrameServer server(config, &target);
    zmq::context_t ctx;
    TestClient reader(ctx, server.endpoint()), stalled(ctx, server.endpoint());
    REQUIRE(code(reader.hello()) == 0);
    REQUIRE(code(stalled.hello()) == 0);
    std::size_t after_warmup = 0;
    int received = 0;
    for (int i = 1; i <= 1000; ++i) {
        server.publish(target.render(i));
        const auto f = reader.receive_type("frame");
        if (!f) break;
        ++received;
        reader.send({{"type", "ready"}});
        if (i == 100) after_warmup = resident_bytes();
    }
    CHECK(received == 1000);
    const std::size_t growth = resident_bytes() - std::min(after_warmup, resident_bytes());
#if defined(__SANITIZE_ADDRESS__)
    // AddressSanitizer holds freed memory in quarantine (256 MB), so resident memory says
    // nothing there; LeakSanitizer checks for leaks instead.
    (void)growth;
#else
    // Measured 72 kB over the last 900 frames of 300 kB raw each: keeping one frame in ten
    // would cost 27 MB.
    CHECK(growth < 1024u * 1024);
#endif
    // The stalled client holds frame 1 and nothing else; when it asks, it gets the newest.
    REQUIRE(stalled.receive_type("frame"));
    CHECK(!stalled.receive_type("frame", 100));
    stalled.send({{"type", "ready"}});
    const auto newest = stalled.receive_type("frame");
    REQUIRE(newest);
    CHECK(newest->header["step"] == 1000);
    CHECK(newest->header["dropped"] == 998);
}
