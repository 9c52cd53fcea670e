// tests/unit/model_compare.hpp — two surface models compared exactly, field by field: every
// field the renderer reads, and the counts that show a different classification.
#pragma once
#include "fluidray/model.hpp"
#include <catch2/catch.hpp>

namespace fluidray::test {

inline void require_same_model(const SurfaceModel& a, const SurfaceModel& b) {
    REQUIRE(a.origin == b.origin);
    REQUIRE(a.h_avg == b.h_avg);
    REQUIRE(a.source_index == b.source_index);
    REQUIRE(a.centre == b.centre);
    REQUIRE(a.G == b.G);
    REQUIRE(a.coeff == b.coeff);
    REQUIRE(a.bounds.size() == b.bounds.size());
    for (std::size_t k = 0; k < a.bounds.size(); ++k) {
        REQUIRE(a.bounds[k].lo == b.bounds[k].lo);
        REQUIRE(a.bounds[k].hi == b.bounds[k].hi);
    }
    REQUIRE(a.inner_centre == b.inner_centre);
    REQUIRE(a.inner_radius == b.inner_radius);
    REQUIRE(a.attribute == b.attribute);
    REQUIRE(a.stats.components == b.stats.components);
    REQUIRE(a.stats.boundary_particles == b.stats.boundary_particles);
    REQUIRE(a.stats.scaling_coeffs == b.stats.scaling_coeffs);
}

} // namespace fluidray::test
