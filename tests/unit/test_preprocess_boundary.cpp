// Boundary classification: the centre-of-mass fallback on a box of fluid, solver kinds with the
// isolated override, and the thick boundary against brute force.
#include "fluidray/generate.hpp"
#include "fluidray/preprocess.hpp"
#include "preprocess/boundary.hpp"
#include <catch2/catch.hpp>
#include <random>

using namespace fluidray;
using fluidray::detail::HashGrid;
using fluidray::detail::NeighbourSearch;
using fluidray::detail::Workspace;

namespace {

Workspace from_data(const ParticleData& d) {
    Workspace ws;
    const std::size_t n = d.count();
    for (std::size_t i = 0; i < n; ++i) {
        ws.x.emplace_back(d.position[3 * i], d.position[3 * i + 1], d.position[3 * i + 2]);
        ws.h.push_back(d.smoothing_length[i]);
    }
    ws.h_avg = ws.h.empty() ? 1.0 : ws.h[0];
    ws.kind.assign(n, 0);
    ws.ghost.assign(n, 0);
    return ws;
}

// Lattice distance of particle (i, j, k) to the nearest face of an n^3 box, in layers.
int depth(std::size_t idx, int n) {
    const int i = static_cast<int>(idx % n), j = static_cast<int>((idx / n) % n),
              k = static_cast<int>(idx / (static_cast<std::size_t>(n) * n));
    return std::min({i, j, k, n - 1 - i, n - 1 - j, n - 1 - k});
}

} // namespace

TEST_CASE("centre-of-mass rule on a box of fluid: faces boundary, deep interior not",
          "[preprocess][boundary]") {
    const int n = 16;
    // Spacing 0.4 h: the paper's ideal spacing.
    Workspace ws = from_data(generate_lattice_block(n, n, n, 0.4, 1.0));
    const HashGrid g(ws.x, 1.0);
    std::vector<uint8_t> thick;
    const PreprocessConfig config;
    const auto counts =
        detail::classify_boundary(ws, NeighbourSearch(ws.x, &g), false, config, thick);
    std::size_t face = 0, deep = 0;
    for (std::size_t i = 0; i < ws.size(); ++i) {
        INFO("particle " << i << " depth " << depth(i, n) << " N_i " << ws.neighbours_h[i]);
        const int d = depth(i, n);
        if (d == 0) {
            ++face;
            REQUIRE(detail::is_boundary_kind(ws.kind[i]));
        }
        if (d >= 3) { // 1.2 h inside every face: a full, balanced neighbourhood
            ++deep;
            REQUIRE(ws.kind[i] == static_cast<int32_t>(Kind::Inner));
        }
        // Thick reaches 0.8 h (2 layers) past the boundary layers, never the deep interior.
        if (d <= 1) REQUIRE(thick[i]);
        if (d >= 6) {
            REQUIRE(!thick[i]);
        }
        // Only the 8 corners have fewer than 20 neighbours (19 at spacing 0.4 h).
        if (ws.kind[i] == static_cast<int32_t>(Kind::Isolated)) REQUIRE(ws.neighbours_h[i] < 20);
    }
    REQUIRE(face > 0);
    REQUIRE(deep > 0);
    REQUIRE(counts.isolated == 8);
    // On an exact lattice the rule marks exactly the two outer layers (offsets 0.2–0.3 h and
    // ~0.15 h); the third layer's offset (~0.02 h) is well below com_offset.
    REQUIRE(counts.boundary == static_cast<std::size_t>(n * n * n - (n - 4) * (n - 4) * (n - 4)));
}

TEST_CASE("solver kinds are kept, sparse particles become isolated, thick = brute force",
          "[preprocess][boundary]") {
    const uint64_t seed = 5;
    INFO("seed " << seed);
    std::mt19937_64 rng(seed);
    std::uniform_real_distribution<double> u(0.0, 1.0);
    // A lattice slab with random solver kinds plus sparse droplets above it.
    ParticleData d = generate_lattice_block(12, 12, 6, 0.4, 1.0);
    Workspace ws = from_data(d);
    const std::size_t slab = ws.size();
    for (int m = 0; m < 40; ++m) {
        ws.x.emplace_back(8.0 * u(rng), 8.0 * u(rng), 6.0 + 8.0 * u(rng));
        ws.h.push_back(1.0);
    }
    ws.kind.resize(ws.size());
    for (std::size_t i = 0; i < ws.size(); ++i)
        ws.kind[i] = static_cast<int32_t>(rng() % 4 == 0 ? 3 : (rng() % 7 == 0 ? 2 : 0));
    ws.ghost.assign(ws.size(), 0);
    const std::vector<int32_t> solver = ws.kind;
    const HashGrid g(ws.x, 1.0);
    std::vector<uint8_t> thick;
    const PreprocessConfig config;
    detail::classify_boundary(ws, NeighbourSearch(ws.x, &g), true, config, thick);
    for (std::size_t i = 0; i < ws.size(); ++i) {
        uint32_t count = 0;
        for (std::size_t j = 0; j < ws.size(); ++j)
            if (j != i && (ws.x[j] - ws.x[i]).squaredNorm() <= ws.h[i] * ws.h[i]) ++count;
        INFO("particle " << i);
        // Counting stops at the isolated threshold for particles the solver calls inner.
        if (solver[i] == 0)
            REQUIRE(ws.neighbours_h[i] == std::min<uint32_t>(count, 20));
        else
            REQUIRE(ws.neighbours_h[i] == count);
        if (count < 20)
            REQUIRE(ws.kind[i] == static_cast<int32_t>(Kind::Isolated));
        else
            REQUIRE(ws.kind[i] == solver[i]);
        if (i >= slab) REQUIRE(ws.kind[i] == static_cast<int32_t>(Kind::Isolated));
        bool want = false;
        for (std::size_t b = 0; b < ws.size() && !want; ++b) {
            const double rb = config.r_boundary * ws.h[b];
            want = detail::is_boundary_kind(ws.kind[b]) &&
                   (ws.x[i] - ws.x[b]).squaredNorm() <= rb * rb;
        }
        REQUIRE(bool(thick[i]) == want);
    }
}

TEST_CASE("preprocess classifies a lattice block without kinds", "[preprocess][boundary]") {
    const ParticleData d = generate_lattice_block(14, 14, 14, 0.4, 1.0);
    const SurfaceModel m = preprocess(d.frame());
    REQUIRE_FALSE(m.stats.kinds_from_solver);
    REQUIRE(m.stats.isolated_particles == 8); // the corners
    REQUIRE(m.stats.boundary_particles > 0);
    REQUIRE(m.stats.inner_particles > 0);
    REQUIRE(m.stats.thick_particles + m.stats.inner_particles == d.count());
    REQUIRE(m.stats.components == 1);
}
