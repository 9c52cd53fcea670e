// Connected components of the thick boundary against a brute-force labelling, with variable h
// (the connection radius is 0.45 max(h_i, h_j)), inner particles -1, any thread count.
#include "preprocess/components.hpp"
#include <catch2/catch.hpp>
#include <functional>
#include <numeric>
#include <omp.h>
#include <random>

using namespace fluidray;
using fluidray::detail::HashGrid;
using fluidray::detail::Workspace;

namespace {

// Blobs of particles plus scattered ones; the last `inner` particles are not thick.
Workspace make_ws(uint64_t seed, std::size_t n, std::size_t inner) {
    std::mt19937_64 rng(seed);
    std::uniform_real_distribution<double> u(0.0, 1.0);
    Workspace ws;
    for (std::size_t i = 0; i < n; ++i) {
        const int blob = static_cast<int>(rng() % 6);
        Eigen::Vector3d c(blob * 3.0, (blob % 2) * 2.0, 0.0);
        ws.x.push_back(c + Eigen::Vector3d(u(rng), u(rng), u(rng)) * (blob == 5 ? 12.0 : 1.6));
        ws.h.push_back(0.15 + 0.35 * u(rng) * u(rng));
    }
    ws.h_avg = std::accumulate(ws.h.begin(), ws.h.end(), 0.0) / static_cast<double>(n);
    ws.n_thick = n - inner;
    return ws;
}

// Smallest member index per particle, by O(n^2) pairs and a plain union-find.
std::vector<int32_t> brute_labels(const Workspace& ws, double rc) {
    const std::size_t n = ws.n_thick;
    std::vector<uint32_t> p(n);
    std::iota(p.begin(), p.end(), 0u);
    std::function<uint32_t(uint32_t)> find = [&](uint32_t a) {
        return p[a] == a ? a : p[a] = find(p[a]);
    };
    for (std::size_t i = 0; i < n; ++i)
        for (std::size_t j = i + 1; j < n; ++j) {
            const Eigen::Vector3d d = ws.x[j] - ws.x[i];
            const double r = rc * std::max(ws.h[i], ws.h[j]);
            if (d.x() * d.x() + d.y() * d.y() + d.z() * d.z() <= r * r) {
                const uint32_t a = find(static_cast<uint32_t>(i)),
                               b = find(static_cast<uint32_t>(j));
                p[std::max(a, b)] = std::min(a, b);
            }
        }
    std::vector<int32_t> out(ws.x.size(), -1);
    std::vector<uint32_t> smallest(n, UINT32_MAX);
    for (std::size_t i = 0; i < n; ++i)
        smallest[find(static_cast<uint32_t>(i))] =
            std::min<uint32_t>(smallest[find(static_cast<uint32_t>(i))], static_cast<uint32_t>(i));
    for (std::size_t i = 0; i < n; ++i)
        out[i] = static_cast<int32_t>(smallest[find(static_cast<uint32_t>(i))]);
    return out;
}

} // namespace

TEST_CASE("components equal a brute-force labelling", "[preprocess][components]") {
    const PreprocessConfig config;
    for (uint64_t seed = 1; seed <= 6; ++seed) {
        INFO("seed " << seed);
        Workspace ws = make_ws(seed, 1500, seed % 2 ? 300 : 0);
        const std::vector<int32_t> want = brute_labels(ws, config.r_component);
        const HashGrid g(ws.x, ws.h_avg, ws.n_thick);
        const std::size_t count = detail::connected_components(ws, g, config);
        REQUIRE(ws.component == want);
        std::size_t roots = 0;
        for (std::size_t i = 0; i < ws.n_thick; ++i)
            roots += want[i] == static_cast<int32_t>(i);
        REQUIRE(count == roots);
        REQUIRE(count > 1);
        REQUIRE(count < ws.n_thick);
    }
}

TEST_CASE("components do not depend on the thread count", "[preprocess][components]") {
    const PreprocessConfig config;
    const uint64_t seed = 42;
    INFO("seed " << seed);
    Workspace a = make_ws(seed, 20000, 1000), b = a;
    const HashGrid g(a.x, a.h_avg, a.n_thick);
    const int saved = omp_get_max_threads();
    omp_set_num_threads(1);
    const std::size_t ca = detail::connected_components(a, g, config);
    omp_set_num_threads(2);
    const std::size_t cb = detail::connected_components(b, g, config);
    omp_set_num_threads(saved);
    REQUIRE(ca == cb);
    REQUIRE(a.component == b.component);
}

TEST_CASE("components: a pair is connected through the larger h only", "[preprocess][components]") {
    Workspace ws;
    ws.x = {{0, 0, 0}, {0.4, 0, 0}, {5, 0, 0}};
    ws.h = {0.5, 1.0, 1.0}; // 0.4 > 0.45 * 0.5 but <= 0.45 * 1.0
    ws.h_avg = 0.8;
    ws.n_thick = 3;
    const HashGrid g(ws.x, ws.h_avg, 3);
    REQUIRE(detail::connected_components(ws, g, PreprocessConfig{}) == 2);
    REQUIRE(ws.component == std::vector<int32_t>{0, 0, 2});
}
