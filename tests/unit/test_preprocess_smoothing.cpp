// Laplacian smoothing (eq. 4–5) against the direct formula on small sets, and the cached
// neighbour lists against brute force.
#include "preprocess/grid.hpp"
#include "preprocess/smoothing.hpp"
#include <algorithm>
#include <catch2/catch.hpp>
#include <omp.h>
#include <random>

using namespace fluidray;
using fluidray::detail::HashGrid;
using fluidray::detail::NeighbourSearch;
using fluidray::detail::Workspace;

namespace {

Workspace make_ws(uint64_t seed, std::size_t n, std::size_t n_thick, double offset) {
    std::mt19937_64 rng(seed);
    std::uniform_real_distribution<double> u(0.0, 1.0);
    Workspace ws;
    for (std::size_t i = 0; i < n; ++i) {
        ws.x.push_back(Eigen::Vector3d::Constant(offset) +
                       Eigen::Vector3d(u(rng), u(rng), u(rng)) * 2.5);
        ws.h.push_back(0.3 + 0.3 * u(rng));
        ws.neighbours_h.push_back(static_cast<uint32_t>(rng() % 40)); // some below 20
        // Three components among the thick particles; inner ones -1.
        ws.component.push_back(i < n_thick ? static_cast<int32_t>(rng() % 3) : -1);
    }
    ws.h_avg = 0.45;
    ws.n_thick = n_thick;
    ws.kind.assign(n, 0);
    ws.ghost.assign(n, 0);
    return ws;
}

} // namespace

TEST_CASE("smoothing equals the direct formula", "[preprocess][smoothing]") {
    const PreprocessConfig config;
    for (double offset : {0.0, 1e6}) {
        double worst = 0.0; // |xs - direct formula| / (1 + offset) over the seeds
        for (uint64_t seed = 1; seed <= 4; ++seed) {
            INFO("seed " << seed << " offset " << offset);
            Workspace ws = make_ws(seed, 400, 250, offset);
            const HashGrid g(ws.x, ws.h_avg);
            const NeighbourSearch search(ws.x, &g);
            detail::smooth_positions(ws, search, config);
            REQUIRE(ws.xs.size() == ws.x.size());
            REQUIRE(ws.nb_offset.size() == ws.n_thick + 1);
            for (std::size_t i = 0; i < ws.x.size(); ++i) {
                if (i >= ws.n_thick) {
                    REQUIRE(ws.xs[i] == ws.x[i]); // inner particles do not move
                    continue;
                }
                const double rs = config.r_smooth * ws.h[i];
                Eigen::Vector3d num = ws.x[i]; // w_ii = 1
                double den = 1.0;
                std::vector<uint32_t> nb;
                for (std::size_t j = 0; j < ws.x.size(); ++j) {
                    if (j == i) continue;
                    const double d = (ws.x[j] - ws.x[i]).norm();
                    if (d <= rs) nb.push_back(static_cast<uint32_t>(j));
                    const bool same = ws.component[j] == ws.component[i] || ws.component[j] == -1;
                    if (d < rs && same) {
                        const double w = 1.0 - std::pow(d / rs, 3.0);
                        num += w * ws.x[j];
                        den += w;
                    }
                }
                const double lambda =
                    ws.neighbours_h[i] < 20 ? config.lambda_isolated : config.lambda;
                const Eigen::Vector3d want = (1.0 - lambda) * ws.x[i] + lambda * num / den;
                INFO("particle " << i);
                worst = std::max(worst, (ws.xs[i] - want).norm() / (1.0 + offset));
                std::vector<uint32_t> cached(ws.nb_index.begin() + ws.nb_offset[i],
                                             ws.nb_index.begin() + ws.nb_offset[i + 1]);
                std::sort(cached.begin(), cached.end());
                REQUIRE(cached == nb);
            }
        }
        // Relative to the offset: the direct formula itself loses digits at 1e6.
        INFO("offset " << offset << " worst |xs - direct| / (1 + offset) " << worst);
        REQUIRE(worst <= 1e-14); // measured 1.0e-15 (offset 0), 5.9e-16 (offset 1e6)
    }
}

TEST_CASE("smoothing moves a surface particle towards its neighbours", "[preprocess][smoothing]") {
    // A flat 7x7 layer with one particle lifted: the pass pulls it most of the way back, to the
    // height eq. 4-5 give.
    Workspace ws;
    for (int j = 0; j < 7; ++j)
        for (int i = 0; i < 7; ++i)
            ws.x.emplace_back(0.4 * i, 0.4 * j, 0.0);
    ws.x[24].z() = 0.2;
    const std::size_t n = ws.x.size();
    ws.h.assign(n, 1.0);
    ws.h_avg = 1.0;
    ws.neighbours_h.assign(n, 30);
    ws.component.assign(n, 0);
    ws.n_thick = n;
    const HashGrid g(ws.x, 1.0);
    detail::smooth_positions(ws, NeighbourSearch(ws.x, &g), PreprocessConfig{});
    // Eq. 4-5 by hand: the others lie in z = 0, so only w_ii = 1 carries the lift 0.2:
    // z' = (1 - lambda) 0.2 + lambda 0.2 / (1 + sum_j w_j), w_j = 1 - (d_j / 1.25)^3.
    double sum_w = 0.0;
    for (std::size_t j = 0; j < n; ++j) {
        if (j == 24) continue;
        const double d = (ws.x[j] - ws.x[24]).norm();
        if (d < 1.25) sum_w += 1.0 - std::pow(d / 1.25, 3);
    }
    const double lambda = PreprocessConfig{}.lambda;
    const double z_want = (1.0 - lambda) * 0.2 + lambda * 0.2 / (1.0 + sum_w);
    INFO("z " << ws.xs[24].z() << " vs " << z_want);
    REQUIRE(std::abs(ws.xs[24].z() - z_want) <= 1e-15); // z' = 0.0304, to rounding
    REQUIRE(std::abs(ws.xs[24].x() - 1.2) <= 1e-15); // symmetric neighbourhood: no sideways pull
    REQUIRE(std::abs(ws.xs[24].y() - 1.2) <= 1e-15);
    // Same particle, but alone in its component among strangers: it stays put.
    ws.component.assign(n, 1);
    ws.component[24] = 24;
    detail::smooth_positions(ws, NeighbourSearch(ws.x, &g), PreprocessConfig{});
    REQUIRE(ws.xs[24] == ws.x[24]);
}

TEST_CASE("smoothing cache is identical for 1 and 2 threads", "[preprocess][smoothing]") {
    const uint64_t seed = 9;
    INFO("seed " << seed);
    Workspace a = make_ws(seed, 30000, 20000, 0.0);
    a.x.resize(30000);
    for (auto& p : a.x)
        p *= 6.0;
    Workspace b = a;
    const HashGrid g(a.x, a.h_avg);
    const int saved = omp_get_max_threads();
    omp_set_num_threads(1);
    detail::smooth_positions(a, NeighbourSearch(a.x, &g), PreprocessConfig{});
    omp_set_num_threads(2);
    detail::smooth_positions(b, NeighbourSearch(b.x, &g), PreprocessConfig{});
    omp_set_num_threads(saved);
    REQUIRE(a.nb_offset == b.nb_offset);
    REQUIRE(a.nb_index == b.nb_index);
    REQUIRE(a.xs == b.xs);
}
