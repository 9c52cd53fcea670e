// Hash grid: queries equal brute force for radii up to several cells, variable h, points far
// from the origin; deterministic order for any thread count; renumbering equals a rebuild.
#include "fluidray/error.hpp"
#include "preprocess/grid.hpp"
#include <algorithm>
#include <catch2/catch.hpp>
#include <cmath>
#include <omp.h>
#include <random>
#include <vector>

using fluidray::detail::HashGrid;

namespace {

struct Cloud {
    std::vector<Eigen::Vector3d> p;
    std::vector<double> h;
    double h_avg = 0.0;
};

// Points in a box with clusters and voids; h log-uniform over a 10x range.
Cloud make_cloud(uint64_t seed, std::size_t n, double offset) {
    std::mt19937_64 rng(seed);
    std::uniform_real_distribution<double> u(0.0, 1.0);
    Cloud c;
    for (std::size_t i = 0; i < n; ++i) {
        Eigen::Vector3d x(u(rng), u(rng), u(rng));
        if (i % 3 == 0) x = Eigen::Vector3d(0.3, 0.6, 0.2) + 0.05 * x; // dense cluster
        c.p.push_back(Eigen::Vector3d::Constant(offset) + 8.0 * x);
        c.h.push_back(0.1 * std::pow(10.0, u(rng)));
    }
    for (double h : c.h)
        c.h_avg += h;
    c.h_avg /= static_cast<double>(n);
    return c;
}

std::vector<uint32_t> brute(const std::vector<Eigen::Vector3d>& P, std::size_t n,
                            const Eigen::Vector3d& q, double r) {
    std::vector<uint32_t> out;
    for (std::size_t j = 0; j < n; ++j) {
        const double dx = P[j].x() - q.x(), dy = P[j].y() - q.y(), dz = P[j].z() - q.z();
        if (dx * dx + dy * dy + dz * dz <= r * r) out.push_back(static_cast<uint32_t>(j));
    }
    return out;
}

std::vector<uint32_t> walk(const HashGrid& g, const Eigen::Vector3d& q, double r) {
    std::vector<uint32_t> out;
    g.for_each_within(q, r, [&](uint32_t j, double) { out.push_back(j); });
    return out;
}

} // namespace

TEST_CASE("grid queries equal brute force with h varying 10x", "[preprocess][grid]") {
    for (double offset : {0.0, 1e6, -3.7e6}) {
        for (uint64_t seed : {1u, 2u, 3u}) {
            INFO("seed " << seed << " offset " << offset);
            const Cloud c = make_cloud(seed, 2500, offset);
            const HashGrid g(c.p, c.h_avg);
            REQUIRE(g.size() == c.p.size());
            std::mt19937_64 rng(seed + 100);
            std::uniform_real_distribution<double> u(-1.0, 9.0);
            for (int k = 0; k < 400; ++k) {
                Eigen::Vector3d q;
                double r;
                if (k % 2 == 0) {
                    const std::size_t i = rng() % c.p.size();
                    q = c.p[i];
                    r = (k % 4 == 0 ? 1.25 : 1.0) * c.h[i] * (k % 8 == 0 ? 3.0 : 1.0);
                } else {
                    q = Eigen::Vector3d::Constant(offset) + Eigen::Vector3d(u(rng), u(rng), u(rng));
                    r = c.h_avg * (0.1 + 0.5 * (k % 11));
                }
                INFO("query " << k << " r " << r << " cells of r " << r / c.h_avg);
                REQUIRE(g.within(q, r) == brute(c.p, c.p.size(), q, r));
            }
        }
    }
}

TEST_CASE("grid: inclusive radius, self, huge and zero radii, empty grid", "[preprocess][grid]") {
    std::vector<Eigen::Vector3d> p = {{0, 0, 0}, {1, 0, 0}, {0, 2, 0}, {0, 0, 3}, {50, 50, 50}};
    const HashGrid g(p, 0.5);
    REQUIRE(g.within(p[0], 1.0) == std::vector<uint32_t>{0, 1}); // distance exactly r counts
    REQUIRE(g.within(p[0], 0.0) == std::vector<uint32_t>{0});
    REQUIRE(g.within(p[0], 1e9).size() == p.size()); // far larger than the occupied cells
    REQUIRE(g.within({1000, 1000, 1000}, 1.0).empty());
    REQUIRE(g.within(p[0], -1.0).empty());
    const std::vector<Eigen::Vector3d> none;
    const HashGrid e(none, 1.0);
    REQUIRE(e.size() == 0);
    REQUIRE(e.within({0, 0, 0}, 10.0).empty());
    REQUIRE_THROWS_AS(HashGrid(p, 0.0), fluidray::Error);
    REQUIRE_THROWS_AS(HashGrid(p, std::nan("")), fluidray::Error);
}

TEST_CASE("grid order is deterministic for 1 and 2 threads", "[preprocess][grid]") {
    const Cloud c = make_cloud(7, 4000, 12.5);
    const int saved = omp_get_max_threads();
    omp_set_num_threads(1);
    const HashGrid g1(c.p, c.h_avg);
    omp_set_num_threads(2);
    const HashGrid g2(c.p, c.h_avg);
    omp_set_num_threads(saved);
    for (std::size_t i = 0; i < c.p.size(); i += 7) {
        INFO("point " << i);
        REQUIRE(walk(g1, c.p[i], 1.25 * c.h[i]) == walk(g2, c.p[i], 1.25 * c.h[i]));
    }
}

TEST_CASE("grid over a prefix, and renumbering equals a rebuild", "[preprocess][grid]") {
    const uint64_t seed = 11;
    INFO("seed " << seed);
    const Cloud c = make_cloud(seed, 3000, 0.0);
    const HashGrid g(c.p, c.h_avg);
    // A permutation: new index of old point j.
    std::vector<uint32_t> to_new(c.p.size());
    for (std::size_t j = 0; j < to_new.size(); ++j)
        to_new[j] = static_cast<uint32_t>(j);
    std::mt19937_64 rng(seed);
    std::shuffle(to_new.begin(), to_new.end(), rng);
    std::vector<Eigen::Vector3d> q(c.p.size());
    for (std::size_t j = 0; j < q.size(); ++j)
        q[to_new[j]] = c.p[j];
    for (std::size_t keep : {q.size(), q.size() / 3, std::size_t(0)}) {
        INFO("keep " << keep);
        const HashGrid fresh(q, c.h_avg, keep);
        const HashGrid renumbered(g, q, to_new, keep);
        REQUIRE(fresh.size() == keep);
        REQUIRE(renumbered.size() == keep);
        REQUIRE(renumbered.cells() == fresh.cells());
        for (std::size_t i = 0; i < q.size(); i += 5) {
            REQUIRE(walk(renumbered, q[i], 1.25 * c.h_avg) == walk(fresh, q[i], 1.25 * c.h_avg));
            REQUIRE(fresh.within(q[i], 2.0 * c.h_avg) == brute(q, keep, q[i], 2.0 * c.h_avg));
        }
    }
}

TEST_CASE("grid on an exact lattice: ties at the radius are inclusive", "[preprocess][grid]") {
    std::vector<Eigen::Vector3d> p;
    for (int k = 0; k < 10; ++k)
        for (int j = 0; j < 10; ++j)
            for (int i = 0; i < 10; ++i)
                p.emplace_back(0.5 * i, 0.5 * j, 0.5 * k);
    const HashGrid g(p, 1.0);
    for (std::size_t i = 0; i < p.size(); i += 13)
        for (double r : {0.5, 1.0, 1.25, 1.5}) {
            INFO("point " << i << " r " << r);
            REQUIRE(g.within(p[i], r) == brute(p, p.size(), p[i], r));
        }
}

TEST_CASE("grid: centre-first visiting finds the same points, and stops when asked",
          "[preprocess][grid]") {
    const uint64_t seed = 13;
    INFO("seed " << seed);
    const Cloud c = make_cloud(seed, 3000, 1e6);
    const HashGrid g(c.p, c.h_avg);
    for (std::size_t i = 0; i < c.p.size(); i += 11) {
        const double r = 1.25 * c.h[i];
        std::vector<uint32_t> got;
        g.visit_centre_first(c.p[i], r, [&](uint32_t j, double, const Eigen::Vector3d& p) {
            REQUIRE(p == c.p[j]);
            got.push_back(j);
            return false;
        });
        std::sort(got.begin(), got.end());
        REQUIRE(got == g.within(c.p[i], r));
        std::size_t seen = 0;
        const bool stopped = g.visit_centre_first(
            c.p[i], r, [&](uint32_t, double, const Eigen::Vector3d&) { return ++seen == 3; });
        REQUIRE(stopped == (got.size() >= 3));
        REQUIRE(seen == std::min<std::size_t>(3, got.size()));
    }
}

TEST_CASE("grid: the dense row table and the hash table visit the same points in one order",
          "[preprocess][grid]") {
    // A compact cloud's occupied box is small, so its grid uses the dense row table; one far
    // point makes the box too large for it, and that grid probes the hash table instead.
    for (uint64_t seed : {21u, 22u}) {
        INFO("seed " << seed);
        const Cloud c = make_cloud(seed, 3000, 0.0);
        std::vector<Eigen::Vector3d> far = c.p;
        far.push_back(Eigen::Vector3d::Constant(1e4));
        const HashGrid dense(c.p, c.h_avg), hashed(far, c.h_avg);
        for (std::size_t i = 0; i < c.p.size(); i += 3) {
            const double r = (i % 2 ? 1.25 : 2.5) * c.h[i];
            INFO("point " << i << " r " << r);
            REQUIRE(walk(dense, c.p[i], r) == walk(hashed, c.p[i], r));
        }
    }
}
