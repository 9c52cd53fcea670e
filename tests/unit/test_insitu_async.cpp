// The asynchronous engine without MPI: a copied frame renders the same image as the solver's
// own memory, the solver's call returns before the frame is built, a frame that finds the
// previous one running is skipped, and a background failure reaches the next call.
#include "fluidray/error.hpp"
#include "fluidray/generate.hpp"
#include "fluidray/insitu.hpp"
#include "fluidray/preprocess.hpp"
#include "insitu/frame_copy.hpp"
#include <catch2/catch.hpp>
#include <condition_variable>
#include <filesystem>
#include <fstream>
#include <mutex>
#include <nlohmann/json.hpp>
#include <vector>

using namespace fluidray;

namespace {

EngineSettings settings_40x30() {
    EngineSettings s;
    s.view.width = 40;
    s.view.height = 30;
    s.view.color_by = "speed";
    s.keep_image = true;
    return s;
}

FrameSource source_of(const ParticleData& data, int64_t step) {
    return [&data, step] {
        FrameInput in;
        in.step = step;
        in.particles = data.frame();
        return in;
    };
}

} // namespace

TEST_CASE("a frame copy holds the same particles, lists rebased", "[insitu]") {
    const ParticleData data = generate_dam_break(800, 4);
    ParticleFrame f = data.frame();
    f.count -= 100; // the last 100 particles play ghosts
    f.ghost_count += 100;
    // Strided float positions and int32 lists that start at offset 5 of their arrays.
    std::vector<float> strided(f.total() * 4);
    for (std::size_t i = 0; i < f.total(); ++i)
        for (int c = 0; c < 3; ++c) strided[i * 4 + c] = static_cast<float>(f.position.get(i, c));
    f.position = {strided.data(), ScalarType::Float32, 4 * sizeof(float), 3};
    std::vector<int32_t> offsets(f.count + 1), indices(5 + 3 * f.count);
    for (std::size_t i = 0; i <= f.count; ++i) offsets[i] = static_cast<int32_t>(5 + 3 * i);
    for (std::size_t k = 5; k < indices.size(); ++k)
        indices[k] = static_cast<int32_t>((k * 7) % f.total());
    f.neighbour_offsets = {offsets.data(), ScalarType::Int32, 0, 1};
    f.neighbour_indices = {indices.data(), ScalarType::Int32, 0, 1};
    f.neighbour_half = true;
    f.neighbour_radius_h = 2.0;
    // Ghost owners (every other ghost a periodic image), strided owner indices.
    const std::size_t ghosts = f.ghost_count;
    std::vector<int32_t> owner(ghosts, 1), periodic(ghosts);
    std::vector<int64_t> owner_index(2 * ghosts);
    for (std::size_t k = 0; k < ghosts; ++k) {
        periodic[k] = static_cast<int32_t>(k % 2);
        owner_index[2 * k] = static_cast<int64_t>(3 * k);
    }
    f.ghost_owner = {owner.data(), ScalarType::Int32, 0, 1};
    f.ghost_owner_index = {owner_index.data(), ScalarType::Int64, 2 * sizeof(int64_t), 1};
    f.ghost_periodic = {periodic.data(), ScalarType::Int32, 0, 1};
    f.ghost_width = 0.75;

    const FrameCopy copy(f, "speed");
    const ParticleFrame& g = copy.frame;
    REQUIRE(g.count == f.count);
    REQUIRE(g.ghost_count == f.ghost_count);
    CHECK(g.position.type == ScalarType::Float32);
    for (std::size_t i = 0; i < f.total(); ++i)
        for (int c = 0; c < 3; ++c) REQUIRE(g.position.get(i, c) == f.position.get(i, c));
    REQUIRE(g.attributes.size() == 1); // the colour attribute only
    CHECK(g.attributes[0].name == f.find_attribute("speed")->name);
    CHECK(g.neighbour_offsets.get_int(0) == 0);
    for (std::size_t i = 0; i < f.count; ++i)
        for (int64_t k = 0; k < 3; ++k)
            REQUIRE(g.neighbour_indices.get_int(g.neighbour_offsets.get_int(i) + k) ==
                    indices[offsets[i] + k]);
    CHECK(g.neighbour_half);
    CHECK(g.neighbour_radius_h == 2.0);
    CHECK(g.ghost_width == 0.75);
    for (std::size_t k = 0; k < f.ghost_count; ++k) {
        REQUIRE(g.ghost_owner.get_int(k) == 1);
        REQUIRE(g.ghost_owner_index.get_int(k) == static_cast<int64_t>(3 * k));
        REQUIRE(g.ghost_periodic.get_int(k) == static_cast<int64_t>(k % 2));
    }
    CHECK(FrameCopy(f, "").frame.attributes.empty());
}

TEST_CASE("async: the same image as sync, the call returns before the frame is built",
          "[insitu]") {
    const ParticleData data = generate_dam_break(6000, 9);
    const std::string dir = "insitu_async_out";
    std::filesystem::remove_all(dir);
    EngineSettings s = settings_40x30();
    InSituEngine sync(-1);
    sync.execute(source_of(data, 3), s);
    REQUIRE(sync.image() != nullptr);

    s.out_dir = dir;
    InSituEngine async(-1, true);
    CHECK(async.counters().async);
    async.execute(source_of(data, 3), s);
    async.wait();
    REQUIRE(async.image() != nullptr);
    CHECK(async.image()->rgba == sync.image()->rgba);
    const EngineCounters c = async.counters();
    CHECK(c.frames_rendered == 1);
    CHECK(c.frames_skipped == 0);
    // The solver waited for the checks and the copy only: measured 2-4 % of preprocess +
    // render here (6000 particles, 40x30).
    CHECK(c.blocked_s < 0.5 * (c.preprocess_s + c.render_s));
    std::ifstream lines(dir + "/stats.jsonl");
    std::string line;
    REQUIRE(std::getline(lines, line));
    const auto j = nlohmann::json::parse(line);
    CHECK(j["async"] == true);
    // The line has the wait up to the hand-over; the counters' also the call's last steps.
    CHECK(j["blocked_s"].get<double>() > 0);
    CHECK(j["blocked_s"].get<double>() <= c.blocked_s);
    CHECK(sync.counters().blocked_s > c.blocked_s);
}

TEST_CASE("async: a frame that finds the previous one running is skipped", "[insitu]") {
    const ParticleData data = generate_dam_break(1500, 2);
    InSituEngine engine(-1, true);
    // A sink that holds the background thread until released keeps the worker busy.
    std::mutex m;
    std::condition_variable cv;
    bool release = false;
    int published = 0;
    engine.set_sink([&](const PublishedFrame&) {
        std::unique_lock<std::mutex> lock(m);
        ++published;
        cv.notify_all();
        cv.wait(lock, [&] { return release; });
    });
    const EngineSettings s = settings_40x30();
    engine.execute(source_of(data, 0), s);
    {
        std::unique_lock<std::mutex> lock(m);
        REQUIRE(cv.wait_for(lock, std::chrono::seconds(60), [&] { return published == 1; }));
    }
    engine.execute(source_of(data, 1), s); // returns at once: the worker is busy
    engine.execute(source_of(data, 2), s);
    CHECK(engine.counters().frames_skipped == 2);
    CHECK(engine.counters().execute_calls == 3);
    {
        std::lock_guard<std::mutex> lock(m);
        release = true;
    }
    cv.notify_all();
    engine.wait();
    engine.execute(source_of(data, 3), s);
    engine.wait();
    CHECK(published == 2);
    CHECK(engine.counters().frames_rendered == 2);
    CHECK(engine.counters().frames_skipped == 2);
}

TEST_CASE("async: a background failure is the next call's error", "[insitu]") {
    const ParticleData data = generate_dam_break(1000, 6);
    const std::string file = "insitu_async_not_a_dir";
    std::ofstream(file) << "x";
    EngineSettings s = settings_40x30();
    s.out_dir = file; // a file: creating the folder fails when the frame is written
    InSituEngine engine(-1, true);
    engine.execute(source_of(data, 4), s); // checks and copy pass: returns
    try {
        engine.wait();
        FAIL("no exception");
    } catch (const Error& e) {
        CHECK(e.stage() == Stage::IO);
        CHECK(e.message().rfind("step 4 (background): ", 0) == 0);
    }
    engine.wait(); // reported once

    // Reported by the next execute, which still starts its own frame.
    engine.execute(source_of(data, 5), s);
    s.out_dir.clear();
    bool thrown = false;
    for (int i = 0; i < 200 && !thrown; ++i) {
        try {
            engine.execute(source_of(data, 6 + i), s);
            engine.wait();
        } catch (const Error& e) {
            thrown = true;
            CHECK(e.message().rfind("step 5 (background): ", 0) == 0);
        }
    }
    CHECK(thrown);
    engine.wait();
    CHECK(engine.image() != nullptr);
}
