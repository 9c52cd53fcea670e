// preprocess() end to end on generated dam breaks: bit-identical for 1 and 2 threads, solver
// neighbour lists equal own search, ghosts stay out of the model, bad input named, edge cases.
#include "fluidray/error.hpp"
#include "fluidray/generate.hpp"
#include "fluidray/preprocess.hpp"
#include "model_compare.hpp"
#include "oracles.hpp"
#include <Eigen/LU>
#include <algorithm>
#include <catch2/catch.hpp>
#include <cmath>
#include <limits>
#include <random>

using namespace fluidray;

namespace {

void require_error(const ParticleFrame& f, Stage stage, const std::vector<std::string>& needles) {
    try {
        preprocess(f);
        FAIL("preprocess accepted a bad frame");
    } catch (const Error& e) {
        INFO(e.what());
        REQUIRE(e.stage() == stage);
        for (const auto& n : needles)
            REQUIRE(std::string(e.what()).find(n) != std::string::npos);
    }
}

} // namespace

TEST_CASE("pipeline: stages, counts and a plausible model", "[preprocess][pipeline]") {
    const uint64_t seed = 3;
    INFO("seed " << seed);
    const ParticleData d = generate_dam_break(30000, seed);
    PreprocessConfig config;
    config.attribute = "SPEED"; // case-insensitive
    const SurfaceModel m = preprocess(d.frame(), config);
    const auto& st = m.stats;
    std::vector<std::string> names;
    for (const auto& s : st.stage_s)
        names.push_back(s.name);
    REQUIRE(names == std::vector<std::string>{"grid", "boundary", "regroup", "components",
                                              "smoothing", "scaling", "kernels", "density"});
    REQUIRE(st.particles == d.count());
    REQUIRE(st.thick_particles + st.inner_particles == d.count());
    REQUIRE(st.thick_particles == m.thick_count());
    REQUIRE(st.kinds_from_solver);
    REQUIRE_FALSE(st.neighbours_from_solver);
    REQUIRE(st.isolated_particles > 0); // the spray
    REQUIRE(st.boundary_particles >= st.isolated_particles);
    REQUIRE(st.components >= 2);
    REQUIRE(st.scaling_fit == ScalingFit::Constant); // one distinct h
    REQUIRE(st.total_s > 0.0);
    REQUIRE(m.h_avg == 1.0f); // the mean of a constant h, exact
    REQUIRE(m.attribute.size() == m.thick_count());
    for (std::size_t k = 0; k < m.thick_count(); k += 97) {
        REQUIRE(m.attribute[k] == static_cast<float>(d.attributes[0][m.source_index[k]]));
        REQUIRE(m.G[k].allFinite());
        REQUIRE(m.coeff[k] > 0.0f);
        // Smoothed centres stay within r_s of the original particle.
        const Eigen::Vector3d orig(d.position[3 * m.source_index[k]],
                                   d.position[3 * m.source_index[k] + 1],
                                   d.position[3 * m.source_index[k] + 2]);
        REQUIRE((m.origin + m.centre[k].cast<double>() - orig).norm() <= 1.25);
    }
    for (float r : m.inner_radius)
        REQUIRE(r == 0.5f);

    SurfaceModel m2 = m;
    attach_attribute(m2, d.frame(), "");
    REQUIRE(m2.attribute.empty());
    attach_attribute(m2, d.frame(), "speed");
    REQUIRE(m2.attribute == m.attribute);
    REQUIRE_THROWS_AS(attach_attribute(m2, d.frame(), "pressure"), Error);
    config.attribute = "pressure";
    REQUIRE_THROWS_AS(preprocess(d.frame(), config), Error);
}

TEST_CASE("pipeline: 1 and 2 threads give bit-identical models", "[preprocess][pipeline]") {
    for (bool kinds : {true, false}) {
        const uint64_t seed = 17;
        INFO("seed " << seed << " kinds " << kinds);
        DamBreakOptions opt;
        opt.kinds = kinds;
        opt.h_variation = 0.2;
        const ParticleData d = generate_dam_break(40000, seed, opt);
        PreprocessConfig config;
        config.attribute = "speed";
        config.threads = 1;
        const SurfaceModel a = preprocess(d.frame(), config);
        config.threads = 2;
        const SurfaceModel b = preprocess(d.frame(), config);
        test::require_same_model(a, b);
        REQUIRE(a.stats.scaling_fit == ScalingFit::Polynomial);
    }
}

TEST_CASE("pipeline: solver neighbour lists give the same model as own search",
          "[preprocess][pipeline]") {
    const uint64_t seed = 23;
    INFO("seed " << seed);
    DamBreakOptions opt;
    opt.h_variation = 0.1;
    const ParticleData d = generate_dam_break(20000, seed, opt);
    const std::size_t n = d.count();
    // Rows with everything within 1.4 h_i (more than required), shuffled, in Int64: found by
    // the test's own exact search (oracles.hpp), not by the library's grid, so a grid bug
    // cannot hide in both.
    std::vector<Eigen::Vector3d> x(n);
    std::vector<double> radius(n);
    for (std::size_t i = 0; i < n; ++i) {
        x[i] = {d.position[3 * i], d.position[3 * i + 1], d.position[3 * i + 2]};
        radius[i] = 1.4 * d.smoothing_length[i];
    }
    std::vector<std::vector<uint32_t>> rows = oracle::all_within(x, radius);
    // Spot-check the oracle itself against the plain O(n^2) scan.
    for (std::size_t i = 0; i < n; i += 997)
        REQUIRE(rows[i] == oracle::within(x, x[i], radius[i]));
    std::vector<int64_t> off{0}, idx;
    std::mt19937_64 rng(seed);
    for (std::size_t i = 0; i < n; ++i) {
        std::vector<uint32_t>& row = rows[i];
        std::shuffle(row.begin(), row.end(), rng);
        idx.insert(idx.end(), row.begin(), row.end());
        off.push_back(static_cast<int64_t>(idx.size()));
    }
    ParticleFrame own = d.frame();
    ParticleFrame with = own;
    with.neighbour_offsets = ArrayView::of(off.data());
    with.neighbour_indices = ArrayView::of(idx.data());
    const SurfaceModel a = preprocess(own), b = preprocess(with);
    REQUIRE(b.stats.neighbours_from_solver);
    REQUIRE_FALSE(a.stats.neighbours_from_solver);
    // Same classification exactly; floating sums in another order agree to rounding.
    REQUIRE(a.source_index == b.source_index);
    REQUIRE(a.stats.components == b.stats.components);
    REQUIRE(a.stats.boundary_particles == b.stats.boundary_particles);
    REQUIRE(a.inner_centre == b.inner_centre);
    double centre_err = 0.0, g_err = 0.0, coeff_err = 0.0;
    for (std::size_t k = 0; k < a.thick_count(); ++k) {
        centre_err = std::max(centre_err, double((a.centre[k] - b.centre[k]).norm()));
        g_err = std::max(g_err, double((a.G[k] - b.G[k]).norm() / a.G[k].norm()));
        coeff_err = std::max(coeff_err, double(std::abs(a.coeff[k] - b.coeff[k]) / a.coeff[k]));
    }
    INFO("max centre difference " << centre_err << " h, relative G " << g_err << ", coefficient "
                                  << coeff_err);
    REQUIRE(centre_err <= 2e-6);  // measured 0 (2 float ulps at |x| ~ 15 h)
    REQUIRE(g_err <= 2.5e-7);     // measured 2.5e-8
    REQUIRE(coeff_err <= 7.5e-7); // measured 7.6e-8
    // Turning the option off ignores the lists.
    PreprocessConfig off_cfg;
    off_cfg.use_solver_neighbours = false;
    const SurfaceModel c = preprocess(with, off_cfg);
    REQUIRE_FALSE(c.stats.neighbours_from_solver);
    test::require_same_model(a, c);
}

TEST_CASE("pipeline: ghosts are neighbours but not in the model", "[preprocess][pipeline]") {
    const uint64_t seed = 29;
    INFO("seed " << seed);
    const ParticleData d = generate_dam_break(20000, seed);
    const std::size_t n = d.count();
    // Owned: x below the split; ghosts: the rest within 2 h of the split, stored after.
    double split = 0.0;
    for (std::size_t i = 0; i < n; ++i)
        split += d.position[3 * i] / static_cast<double>(n);
    std::vector<std::size_t> owned, ghosts;
    for (std::size_t i = 0; i < n; ++i) {
        const double xx = d.position[3 * i];
        if (xx < split)
            owned.push_back(i);
        else if (xx < split + 2.0)
            ghosts.push_back(i);
    }
    ParticleData p;
    for (auto list : {&owned, &ghosts})
        for (std::size_t i : *list) {
            for (int c = 0; c < 3; ++c) {
                p.position.push_back(d.position[3 * i + c]);
                p.velocity.push_back(d.velocity[3 * i + c]);
            }
            p.smoothing_length.push_back(d.smoothing_length[i]);
            p.kind.push_back(d.kind[i]);
        }
    ParticleFrame f = p.frame();
    f.count = owned.size();
    f.ghost_count = ghosts.size();
    const SurfaceModel m = preprocess(f);
    REQUIRE(m.stats.particles == owned.size());
    REQUIRE(m.thick_count() + m.inner_count() == owned.size());
    for (uint32_t s : m.source_index)
        REQUIRE(s < owned.size());
    // The ghost layer (2 h) covers every boundary particle within r_b of an owned one and
    // their neighbourhoods within h: the thick set is that of the whole frame.
    const SurfaceModel whole = preprocess(d.frame());
    std::vector<uint32_t> pos_of(n, UINT32_MAX), want;
    for (std::size_t o = 0; o < owned.size(); ++o)
        pos_of[owned[o]] = static_cast<uint32_t>(o);
    for (uint32_t s : whole.source_index)
        if (pos_of[s] != UINT32_MAX) want.push_back(pos_of[s]);
    std::sort(want.begin(), want.end());
    std::vector<uint32_t> got = m.source_index;
    std::sort(got.begin(), got.end());
    REQUIRE(got == want);
    // Without the ghosts the cut itself is different (no neighbours across it).
    ParticleFrame alone = f;
    alone.ghost_count = 0;
    const SurfaceModel m0 = preprocess(alone);
    REQUIRE(m0.thick_count() + m0.inner_count() == owned.size());
    // ... and the kernels at the cut: with ghosts they match the whole frame's, alone not.
    std::vector<int64_t> k_whole(n, -1);
    for (std::size_t k = 0; k < whole.thick_count(); ++k)
        k_whole[whole.source_index[k]] = k;
    auto err_at_cut = [&](const SurfaceModel& mm) {
        double e = 0.0;
        for (std::size_t k = 0; k < mm.thick_count(); ++k) {
            const std::size_t orig = owned[mm.source_index[k]];
            if (d.position[3 * orig] < split - 0.5 || k_whole[orig] < 0) continue;
            e += (mm.G[k] - whole.G[static_cast<std::size_t>(k_whole[orig])]).norm();
        }
        return e;
    };
    const double with_ghosts = err_at_cut(m), without = err_at_cut(m0);
    INFO("G error at the cut: with ghosts " << with_ghosts << ", without " << without);
    REQUIRE(without > 0.0);
    REQUIRE(with_ghosts < 1e-3 * without); // measured 0.0199 vs 204: 9.8e-5
}

TEST_CASE("pipeline: bad input is rejected naming array and index", "[preprocess][pipeline]") {
    ParticleData d = generate_dam_break(2000, 1);
    d.position[3 * 7 + 1] = std::numeric_limits<double>::quiet_NaN();
    require_error(d.frame(), Stage::Input, {"position", "7"});
    d = generate_dam_break(2000, 1);
    d.smoothing_length[3] = -1.0;
    require_error(d.frame(), Stage::Input, {"smoothing_length", "3"});
    d = generate_dam_break(2000, 1);
    d.kind[11] = 9;
    require_error(d.frame(), Stage::Input, {"kind", "11"});
    d = generate_dam_break(2000, 1);
    ParticleFrame f = d.frame();
    std::vector<int32_t> off(f.count + 1, 0), idx{0};
    off.back() = 1;
    idx[0] = static_cast<int32_t>(f.count + 5);
    f.neighbour_offsets = ArrayView::of(off.data());
    f.neighbour_indices = ArrayView::of(idx.data());
    require_error(f, Stage::Input, {"neighbour_indices"});
    PreprocessConfig bad;
    bad.r_smooth = 0.0;
    REQUIRE_THROWS_AS(preprocess(d.frame(), bad), Error);
}

TEST_CASE("pipeline: empty frame and single particle", "[preprocess][pipeline]") {
    ParticleFrame empty;
    empty.constant_h = 0.25;
    const SurfaceModel e = preprocess(empty);
    REQUIRE(e.thick_count() == 0);
    REQUIRE(e.inner_count() == 0);
    REQUIRE(e.h_avg == 0.25f);
    REQUIRE(e.stats.particles == 0);

    const std::vector<double> one{1e6, -2e6, 3.5};
    ParticleFrame f;
    f.count = 1;
    f.position = ArrayView::of(one.data(), 3);
    f.constant_h = 0.01;
    const SurfaceModel m = preprocess(f);
    REQUIRE(m.thick_count() == 1);
    REQUIRE(m.stats.isolated_particles == 1);
    REQUIRE(m.stats.components == 1);
    REQUIRE(m.G[0].allFinite());
    REQUIRE(m.G[0].determinant() > 0.0f);
    REQUIRE((m.origin + m.centre[0].cast<double>() - Eigen::Vector3d(1e6, -2e6, 3.5)).norm() <
            1e-9);
}

TEST_CASE("pipeline: renumbering the particles permutes the model", "[preprocess][pipeline]") {
    // Neighbour visiting order depends on positions only, so a shuffled frame gives the same
    // classification, components and smoothed centres (what a different rank decomposition
    // needs).
    const uint64_t seed = 31;
    INFO("seed " << seed);
    DamBreakOptions opt;
    opt.h_variation = 0.1;
    const ParticleData d = generate_dam_break(15000, seed, opt);
    const std::size_t n = d.count();
    std::vector<uint32_t> perm(n); // new index -> old index
    for (std::size_t i = 0; i < n; ++i)
        perm[i] = static_cast<uint32_t>(i);
    std::mt19937_64 rng(seed);
    std::shuffle(perm.begin(), perm.end(), rng);
    ParticleData s = d;
    for (std::size_t i = 0; i < n; ++i) {
        for (int c = 0; c < 3; ++c) {
            s.position[3 * i + c] = d.position[3 * perm[i] + c];
            s.velocity[3 * i + c] = d.velocity[3 * perm[i] + c];
        }
        s.smoothing_length[i] = d.smoothing_length[perm[i]];
        s.kind[i] = d.kind[perm[i]];
        s.attributes[0][i] = d.attributes[0][perm[i]];
    }
    PreprocessConfig config;
    config.scaling_samples = 1 << 30; // every inner particle: the sample is numbering-free
    const SurfaceModel a = preprocess(d.frame(), config), b = preprocess(s.frame(), config);
    REQUIRE(a.thick_count() == b.thick_count());
    REQUIRE(a.stats.components == b.stats.components);
    std::vector<int64_t> ka(n, -1);
    double g_err = 0.0, coeff_err = 0.0;
    for (std::size_t k = 0; k < a.thick_count(); ++k)
        ka[a.source_index[k]] = static_cast<int64_t>(k);
    for (std::size_t k = 0; k < b.thick_count(); ++k) {
        const int64_t k0 = ka[perm[b.source_index[k]]];
        REQUIRE(k0 >= 0);
        REQUIRE(b.centre[k] == a.centre[static_cast<std::size_t>(k0)]);
        // Classification and smoothing are bit-exact; the kernels agree to rounding (the
        // degree-4 scaling fit is sensitive to the last digits of its sums).
        const auto ka0 = static_cast<std::size_t>(k0);
        g_err = std::max(g_err, double((b.G[k] - a.G[ka0]).norm() / a.G[ka0].norm()));
        coeff_err =
            std::max(coeff_err, double(std::abs(b.coeff[k] - a.coeff[ka0]) / a.coeff[ka0]));
    }
    INFO("max relative G difference " << g_err << ", coefficient " << coeff_err);
    REQUIRE(g_err <= 3e-7);       // measured 2.8e-8
    REQUIRE(coeff_err <= 2.5e-7); // measured 0 (2 float ulps)
}
