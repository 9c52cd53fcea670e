// ParticleFrame views and validation: strided reads, and bad input named by array and index.
#include "fluidray/error.hpp"
#include "fluidray/frame.hpp"
#include <catch2/catch.hpp>
#include <cmath>
#include <limits>
#include <vector>

using namespace fluidray;

namespace {
ParticleFrame frame_of(const std::vector<double>& pos, const std::vector<float>& h) {
    ParticleFrame f;
    f.count = h.size();
    f.position = ArrayView::of(pos.data(), 3);
    f.smoothing_length = ArrayView::of(h.data(), 1);
    return f;
}
void require_error_mentions(const ParticleFrame& f, const std::string& needle) {
    try {
        validate(f);
        FAIL("validate accepted a bad frame; expected an error mentioning '" << needle << "'");
    } catch (const Error& e) {
        INFO(e.what());
        REQUIRE(e.stage() == Stage::Input);
        REQUIRE(std::string(e.what()).find(needle) != std::string::npos);
    }
}
} // namespace

TEST_CASE("strided views read interleaved float and double records", "[core][frame]") {
    struct Rec {
        float x, y, z;
        double h;
        int32_t kind;
    };
    std::vector<Rec> recs = {{1, 2, 3, 0.5, 3}, {4, 5, 6, 0.25, 0}};
    ArrayView pos{&recs[0].x, ScalarType::Float32, sizeof(Rec), 3};
    ArrayView h{&recs[0].h, ScalarType::Float64, sizeof(Rec), 1};
    ArrayView k{&recs[0].kind, ScalarType::Int32, sizeof(Rec), 1};
    REQUIRE(pos.vec3(1) == Eigen::Vector3d(4, 5, 6));
    REQUIRE(h.get(1) == 0.25);
    REQUIRE(k.get_int(0) == 3);
    ParticleFrame f;
    f.count = 2;
    f.position = pos;
    f.smoothing_length = h;
    f.kind = k;
    REQUIRE_NOTHROW(validate(f));
}

TEST_CASE("validation names the array and index of bad input", "[core][frame]") {
    const double nan = std::numeric_limits<double>::quiet_NaN();
    std::vector<double> pos = {0, 0, 0, 1, 1, 1, 2, 2, 2};
    std::vector<float> h = {0.1f, 0.1f, 0.1f};
    REQUIRE_NOTHROW(validate(frame_of(pos, h)));

    SECTION("NaN position") {
        pos[4] = nan;
        require_error_mentions(frame_of(pos, h), "'position' has a non-finite value at index 1");
    }
    SECTION("h <= 0") {
        h[2] = 0.0f;
        require_error_mentions(frame_of(pos, h), "'smoothing_length' has h = 0 at index 2");
    }
    SECTION("NaN h") {
        h[0] = std::nanf("");
        require_error_mentions(frame_of(pos, h), "at index 0");
    }
    SECTION("null data with non-zero count") {
        ParticleFrame f = frame_of(pos, h);
        f.position.data = nullptr;
        require_error_mentions(f, "'position' is null");
    }
    SECTION("no h at all") {
        ParticleFrame f = frame_of(pos, h);
        f.smoothing_length = {};
        require_error_mentions(f, "constant h");
    }
    SECTION("kind out of range") {
        std::vector<int32_t> kind = {0, 7, 3};
        ParticleFrame f = frame_of(pos, h);
        f.kind = ArrayView::of(kind.data());
        require_error_mentions(f, "'kind' has code 7 at index 1");
    }
    SECTION("neighbour index out of range") {
        std::vector<int32_t> off = {0, 1, 2, 3};
        std::vector<int32_t> idx = {1, 2, 9};
        ParticleFrame f = frame_of(pos, h);
        f.neighbour_offsets = ArrayView::of(off.data());
        f.neighbour_indices = ArrayView::of(idx.data());
        require_error_mentions(f, "'neighbour_indices' has index 9 at entry 2");
    }
    SECTION("an empty frame is valid") {
        ParticleFrame f;
        f.constant_h = 1.0;
        REQUIRE_NOTHROW(validate(f));
    }
}
