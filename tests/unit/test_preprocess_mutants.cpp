// Tests written for mutants of scripts/mutations.txt that the rest of the suite let survive
// (docs/TESTING.md, "Mutation testing"); each names the mutant it kills.
#include "preprocess/workspace.hpp"
#include <catch2/catch.hpp>
#include <cmath>
#include <vector>

using namespace fluidray;

// Kills scaling-buckets (5 buckets instead of 20): with 20 samples at evenly spaced t, one per
// bucket, a degree-4 fit of k_s = 1 + t^4 is exact; fewer buckets average several samples of
// the convex t^4 and the fit moves off the curve (~1 % with 5 buckets).
TEST_CASE("scaling: 20 buckets and degree 4 reproduce a quartic exactly", "[preprocess][scaling]") {
    const PreprocessConfig cfg; // 20 buckets, degree <= 4
    std::vector<double> hs, ks;
    for (int i = 0; i < 20; ++i) {
        const double t = 1.0 + i / 19.0;
        hs.push_back(t);
        ks.push_back(1.0 + std::pow(t, 4));
    }
    const detail::ScalingCurve c = detail::fit_scaling_pairs(hs, ks, 1.0, 1.0, 2.0, cfg);
    REQUIRE(c.fit == ScalingFit::Polynomial);
    REQUIRE(c.coeffs.size() == 5);
    double worst = 0.0;
    for (std::size_t i = 0; i < hs.size(); ++i)
        worst = std::max(worst, std::abs(c(hs[i]) - ks[i]) / ks[i]);
    CHECK(worst < 1e-14); // measured 8.9e-16; 1.0e-2 with 5 buckets
}
