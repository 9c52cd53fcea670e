// The in-situ engine without MPI: the sink sees every published frame (execute and
// render_again) with its stats, errors carry stage and code, and both stats paths share one
// writer with the same field shapes.
#include "fluidray/error.hpp"
#include "fluidray/generate.hpp"
#include "fluidray/insitu.hpp"
#include "fluidray/io.hpp"
#include "fluidray/stats.hpp"
#include <catch2/catch.hpp>
#include <nlohmann/json.hpp>
#include <vector>

using namespace fluidray;

namespace {

struct Seen {
    int frames = 0, rerenders = 0;
    int64_t last_step = -1;
    int width = 0;
    std::vector<uint8_t> last_rgba;
    nlohmann::json last_stats;
};

EngineSettings small_settings() {
    EngineSettings s;
    s.view.width = 40;
    s.view.height = 30;
    s.view.color_by = "speed";
    return s;
}

} // namespace

TEST_CASE("the sink receives every published frame with its stats", "[insitu]") {
    const ParticleData block = generate_lattice_block(10, 6, 6, 0.4, 1.0);
    InSituEngine engine(-1);
    Seen seen;
    engine.set_sink([&](const PublishedFrame& p) {
        ++seen.frames;
        seen.rerenders += p.rerender ? 1 : 0;
        seen.last_step = p.step;
        seen.width = p.image->width;
        seen.last_rgba = p.image->rgba;
        seen.last_stats = nlohmann::json::parse(*p.stats_json);
    });
    const EngineSettings s = small_settings();
    const auto source = [&] {
        FrameInput in;
        in.step = 12;
        in.time = 1.5;
        in.particles = block.frame(1.0);
        return in;
    };
    // A sink counts as someone looking: the frame is rendered without any output set.
    engine.execute(source, s);
    CHECK(seen.frames == 1);
    CHECK(seen.last_step == 12);
    CHECK(seen.width == 40);
    CHECK(seen.last_stats["step"] == 12);
    CHECK(seen.last_stats["particles"] == 360);
    CHECK(seen.last_stats["scaling_fit"].is_object());
    CHECK(seen.last_stats["image"].is_null());
    REQUIRE(engine.image() != nullptr);
    CHECK(engine.image()->rgba == seen.last_rgba);

    ViewSettings other = s.view;
    other.width = 24;
    other.height = 18;
    other.mode = RenderMode::Shadows;
    engine.render_again(other, s);
    CHECK(seen.frames == 2);
    CHECK(seen.rerenders == 1);
    CHECK(seen.width == 24);
    CHECK(seen.last_stats["mode"] == "shadows");
    CHECK(seen.last_stats["step"] == 12); // the model's frame
    CHECK(engine.counters().frames_rendered == 2);
    CHECK(engine.counters().frames_processed == 1);

    // A frame skipped by `every` publishes nothing.
    EngineSettings sparse = s;
    sparse.every = 5;
    engine.execute(source, sparse);
    CHECK(seen.frames == 2);
    CHECK(engine.counters().execute_calls == 2);
}

TEST_CASE("engine errors carry stage and code; the previous image stays", "[insitu]") {
    InSituEngine engine(-1);
    const EngineSettings s = small_settings();
    try {
        engine.render_again(s.view, s);
        FAIL("no exception");
    } catch (const Error& e) {
        CHECK(e.code() == ErrorCode::InvalidOperation);
        CHECK(e.rank() == -1);
    }
    ParticleData block = generate_lattice_block(8, 5, 5, 0.4, 1.0);
    block.position[7] = std::numeric_limits<double>::quiet_NaN(); // particle 2, component 1
    try {
        engine.execute(
            [&] {
                FrameInput in;
                in.particles = block.frame(1.0);
                in.array_prefix = "frame->";
                return in;
            },
            s);
        FAIL("no exception");
    } catch (const Error& e) {
        CHECK(e.stage() == Stage::Input);
        CHECK(e.code() == ErrorCode::InvalidArgument);
        CHECK(e.message() == "frame->position has a non-finite value at index 2 (component 1)");
    }
    CHECK(engine.image() == nullptr);
    CHECK(engine.counters().execute_calls == 0);
}

TEST_CASE("offline and in-situ stats share one writer: same fields, same shapes", "[insitu]") {
    SurfaceModel model;
    model.stats.particles = 7;
    model.stats.stage_s = {{"grid", 0.5}};
    model.stats.scaling_coeffs = {1.0, 0.25};
    FrameStats s;
    s.model = &model;
    s.render.rays = 100;
    s.render.samples = 4000;
    s.width = 4;
    s.height = 3;
    s.camera = Camera{};
    FrameStats offline = s, in_situ = s;
    offline.offline = FrameStats::Offline{"in.vtk", "out.png", "", 0.1, 0.2, 0.3};
    in_situ.in_situ = FrameStats::InSitu{};
    const nlohmann::json a = nlohmann::json::parse(stats_json(offline, 2));
    const nlohmann::json b = nlohmann::json::parse(stats_json(in_situ));
    int shared = 0;
    for (auto it = a.begin(); it != a.end(); ++it) {
        if (!b.contains(it.key())) continue;
        ++shared;
        INFO(it.key());
        CHECK(it.value().type() == b[it.key()].type());
    }
    CHECK(shared >= 28); // every model and render field; measured 29
    for (const char* key : {"scaling_fit", "rays", "samples", "kernels_gathered", "preprocess_s",
                            "full_pass_rays", "secondary_rays", "camera", "h_avg"}) {
        INFO(key);
        CHECK(a.contains(key));
        CHECK(b.contains(key));
    }
    CHECK(b["scaling_fit"]["coeffs"][1] == 0.25);
    CHECK(a["preprocess_s"]["grid"] == 0.5);
    CHECK(a.contains("read_s"));
    CHECK_FALSE(b.contains("read_s"));
    CHECK(b.contains("gather_s"));
    CHECK_FALSE(a.contains("gather_s"));
}
