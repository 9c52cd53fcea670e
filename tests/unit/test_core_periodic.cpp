// FrameWithoutImages: periodic images left out of a frame, every other particle bit for bit in
// its order, ghost arrays and neighbour rows remapped; zero copy when there is no image.
#include "core/periodic.hpp"
#include <catch2/catch.hpp>
#include <vector>

using namespace fluidray;

TEST_CASE("FrameWithoutImages: images dropped, the rest packed in order, rows remapped",
          "[core][periodic][issue9]") {
    // 3 owned, then ghosts 3..7 of which 4 and 6 are images; interleaved float records.
    struct Rec {
        float x[3];
        double h;
        int32_t kind;
        float speed;
    };
    std::vector<Rec> p;
    for (int i = 0; i < 8; ++i)
        p.push_back({{float(i), float(2 * i), 0.5f}, 1.0 + 0.01 * i, i % 4, 10.0f + float(i)});
    const std::vector<int32_t> periodic = {0, 1, 0, 1, 0}, owner = {1, 0, 2, 1, 1};
    const std::vector<int64_t> owner_index = {10, 11, 12, 13, 14};
    const std::vector<int64_t> off = {0, 3, 4, 6};
    const std::vector<int64_t> idx = {1, 4, 3, 6, 7, 0}; // rows 0: 1 4 3 | 1: 6 | 2: 7 0
    ParticleFrame f;
    f.count = 3;
    f.ghost_count = 5;
    f.position = {&p[0].x, ScalarType::Float32, sizeof(Rec), 3};
    f.smoothing_length = {&p[0].h, ScalarType::Float64, sizeof(Rec), 1};
    f.kind = {&p[0].kind, ScalarType::Int32, sizeof(Rec), 1};
    f.attributes = {{"speed", {&p[0].speed, ScalarType::Float32, sizeof(Rec), 1}},
                    {"other", {&p[0].speed, ScalarType::Float32, sizeof(Rec), 1}}};
    f.neighbour_offsets = ArrayView::of(off.data());
    f.neighbour_indices = ArrayView::of(idx.data());
    f.neighbour_half = true;
    f.neighbour_radius_h = 1.5;
    f.ghost_owner = ArrayView::of(owner.data());
    f.ghost_owner_index = ArrayView::of(owner_index.data());
    f.ghost_periodic = ArrayView::of(periodic.data());
    f.ghost_width = 3.0;

    const FrameWithoutImages closed(f, "speed");
    const ParticleFrame& c = closed.frame();
    REQUIRE(closed.dropped() == 2);
    REQUIRE(c.count == 3);
    REQUIRE(c.ghost_count == 3);
    const std::vector<std::size_t> from = {0, 1, 2, 3, 5, 7};
    for (std::size_t k = 0; k < from.size(); ++k) {
        INFO("particle " << k);
        REQUIRE(c.position.type == ScalarType::Float32);
        REQUIRE(c.position.vec3(k) == f.position.vec3(from[k]));
        REQUIRE(c.h(k) == f.h(from[k]));
        REQUIRE(c.kind.get_int(k) == f.kind.get_int(from[k]));
        REQUIRE(c.attributes.size() == 1);
        REQUIRE(c.attributes[0].view.get(k) == f.attributes[0].view.get(from[k]));
    }
    for (std::size_t g = 0; g < 3; ++g) {
        REQUIRE(closed.input_ghost(g) == from[3 + g]);
        REQUIRE(c.ghost_owner.get_int(g) == owner[from[3 + g] - 3]);
        REQUIRE(c.ghost_owner_index.get_int(g) == owner_index[from[3 + g] - 3]);
    }
    REQUIRE(c.ghost_periodic.empty());
    REQUIRE(c.ghost_width == 3.0);
    REQUIRE(c.neighbour_half);
    REQUIRE(c.neighbour_radius_h == 1.5);
    // Rows without 4 and 6; 3 stays 3, 5 becomes 4, 7 becomes 5.
    std::vector<int64_t> got_off, got_idx;
    for (std::size_t i = 0; i <= 3; ++i)
        got_off.push_back(c.neighbour_offsets.get_int(i));
    for (std::size_t k = 0; k < static_cast<std::size_t>(got_off.back()); ++k)
        got_idx.push_back(c.neighbour_indices.get_int(k));
    REQUIRE(got_off == std::vector<int64_t>{0, 2, 2, 4});
    REQUIRE(got_idx == std::vector<int64_t>{1, 3, 5, 0});
    REQUIRE_NOTHROW(validate(c, [] {
        ValidateOptions o;
        o.ranks = 3;
        return o;
    }()));
}

TEST_CASE("FrameWithoutImages: without images the frame itself, zero copy",
          "[core][periodic][issue9]") {
    const std::vector<double> pos = {0, 0, 0, 1, 0, 0, 2, 0, 0};
    const std::vector<int32_t> periodic = {0, 0};
    ParticleFrame f;
    f.count = 1;
    f.ghost_count = 2;
    f.position = ArrayView::of(pos.data(), 3);
    f.constant_h = 1.0;
    for (bool flags : {false, true}) {
        f.ghost_periodic = flags ? ArrayView::of(periodic.data()) : ArrayView{};
        const FrameWithoutImages closed(f, "");
        REQUIRE(closed.dropped() == 0);
        REQUIRE(closed.frame().position.data == pos.data());
        REQUIRE(closed.frame().ghost_count == 2);
        REQUIRE(closed.input_ghost(1) == 2);
    }
}
