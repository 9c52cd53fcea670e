// The paper's scenes (generate_scene) at small counts: deterministic for a seed, about the
// asked count, finite arrays, and after preprocess a thick fraction near the one measured for
// the scene at that count (it sits in unit_preprocess because it needs preprocess).
#include "fluidray/generate.hpp"
#include "fluidray/preprocess.hpp"
#include <catch2/catch.hpp>
#include <cmath>

using namespace fluidray;

namespace {

struct Case {
    PaperScene scene;
    double thick; // measured thick fraction at 30 000 particles, seed 5
};

bool all_finite(const std::vector<double>& v) {
    for (double x : v)
        if (!std::isfinite(x)) return false;
    return true;
}

} // namespace

TEST_CASE("scenes: names round-trip and the paper's counts", "[io][scenes]") {
    for (PaperScene s : {PaperScene::Sloshing, PaperScene::DamBreak, PaperScene::WaterCrossing,
                         PaperScene::Droplet, PaperScene::DoubleDamBreak}) {
        REQUIRE(scene_from_name(scene_name(s)) == s);
        REQUIRE(scene_paper_particles(s) >= 457000);
    }
    REQUIRE(!scene_from_name("sponza"));
    REQUIRE(scene_paper_particles(PaperScene::WaterCrossing) == 2153000);
    REQUIRE(scene_paper_particles(PaperScene::Droplet) == 3765000);
}

TEST_CASE("scenes: deterministic, about the asked count, finite, thick fraction as measured",
          "[io][scenes]") {
    const uint64_t seed = 5;
    const std::size_t n = 30000;
    // Measured (2 threads): 87.2, 84.3, 88.8, 78.0, 69.5 %; the paper's counts are thinner.
    const Case cases[] = {{PaperScene::Sloshing, 0.872},
                          {PaperScene::DamBreak, 0.843},
                          {PaperScene::WaterCrossing, 0.888},
                          {PaperScene::Droplet, 0.780},
                          {PaperScene::DoubleDamBreak, 0.695}};
    for (const Case& c : cases) {
        INFO(scene_name(c.scene) << ", seed " << seed);
        const ParticleData a = generate_scene(c.scene, n, seed);
        const ParticleData b = generate_scene(c.scene, n, seed);
        REQUIRE(a.position == b.position);
        REQUIRE(a.velocity == b.velocity);
        REQUIRE(a.smoothing_length == b.smoothing_length);
        REQUIRE(a.kind == b.kind);
        REQUIRE(a.attributes == b.attributes);
        REQUIRE(generate_scene(c.scene, n, seed + 1).position != a.position);
        REQUIRE(a.count() >= 9 * n / 10);
        REQUIRE(a.count() <= 11 * n / 10);
        REQUIRE(a.kind.size() == a.count());
        REQUIRE(all_finite(a.position));
        REQUIRE(all_finite(a.velocity));
        REQUIRE(all_finite(a.smoothing_length));
        for (double h : a.smoothing_length)
            REQUIRE(h > 0.0);
        // Something moves fast enough to stretch isolated particles.
        double v_max = 0.0;
        for (double v : a.attributes[0])
            v_max = std::max(v, v_max);
        REQUIRE(v_max > 5.0);
        PreprocessConfig config;
        config.threads = 2;
        const SurfaceModel m = preprocess(a.frame(), config);
        const double thick = static_cast<double>(m.stats.thick_particles) / a.count();
        REQUIRE(thick > c.thick - 0.05);
        REQUIRE(thick < c.thick + 0.05);
    }
}
