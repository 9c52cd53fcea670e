// ParticleFrame views and validation: strided reads, bad input named by array and index, the
// solver's ghosts (owners, periodic images) and how its lists were built (half, self, radius).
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

namespace {

// A 6 x 6 x 6 lattice block at spacing 0.4 h (h = 1): the first `owned` particles owned, the
// rest ghosts, and rows of every particle within `radius` h (self excluded) kept by `keep`.
struct Block {
    std::vector<double> pos;
    std::vector<int32_t> off{0}, idx;
    std::size_t owned;

    explicit Block(std::size_t owned_count) : owned(owned_count) {
        for (int k = 0; k < 6; ++k)
            for (int j = 0; j < 6; ++j)
                for (int i = 0; i < 6; ++i)
                    pos.insert(pos.end(), {0.4 * i, 0.4 * j, 0.4 * k});
    }
    std::size_t total() const { return pos.size() / 3; }
    Eigen::Vector3d x(std::size_t i) const { return {pos[3 * i], pos[3 * i + 1], pos[3 * i + 2]}; }
    template <class Keep> void rows(double radius, Keep keep) {
        off.assign(1, 0);
        idx.clear();
        for (std::size_t i = 0; i < owned; ++i) {
            for (std::size_t j = 0; j < total(); ++j)
                if (j != i && (x(j) - x(i)).norm() <= radius && keep(i, j))
                    idx.push_back(static_cast<int32_t>(j));
            off.push_back(static_cast<int32_t>(idx.size()));
        }
    }
    ParticleFrame frame() const {
        ParticleFrame f;
        f.count = owned;
        f.ghost_count = total() - owned;
        f.position = ArrayView::of(pos.data(), 3);
        f.constant_h = 1.0;
        if (!off.empty() && off.size() == owned + 1) {
            f.neighbour_offsets = ArrayView::of(off.data());
            f.neighbour_indices = ArrayView::of(idx.data());
        }
        return f;
    }
};

void require_refused(const ParticleFrame& f, const ValidateOptions& o, const std::string& needle) {
    try {
        validate(f, o);
        FAIL("validate accepted a bad frame; expected an error mentioning '" << needle << "'");
    } catch (const Error& e) {
        INFO(e.what());
        REQUIRE(e.stage() == Stage::Input);
        REQUIRE(std::string(e.message()).find(needle) != std::string::npos);
    }
}

} // namespace

TEST_CASE("validation of the solver's ghosts: owners, own ghosts, periodic flags",
          "[core][frame][issue9]") {
    Block b(200); // 16 ghosts
    std::vector<int32_t> owner(16, 1), periodic(16, 0);
    std::vector<int64_t> index(16);
    for (std::size_t g = 0; g < 16; ++g)
        index[g] = static_cast<int64_t>(g);
    ParticleFrame f = b.frame();
    f.ghost_owner = ArrayView::of(owner.data());
    f.ghost_owner_index = ArrayView::of(index.data());
    f.ghost_periodic = ArrayView::of(periodic.data());
    ValidateOptions two;
    two.ranks = 2;
    REQUIRE_NOTHROW(validate(f, two));

    SECTION("owner ranks outside the communicator") {
        require_refused(f, {},
                        "array 'ghost_owner' is rank 1 at ghost 0 (frame index 200), "
                        "outside 0..0 (the communicator has 1 rank)");
        owner[5] = -1;
        require_refused(f, two, "is rank -1 at ghost 5 (frame index 205), outside 0..1");
    }
    SECTION("a negative owner index (one beyond the owner's count is checked by the owner)") {
        index[3] = -4;
        require_refused(f, two, "array 'ghost_owner_index' is -4 at ghost 3 (frame index 203)");
        index[3] = 1000000; // only the owner can tell
        REQUIRE_NOTHROW(validate(f, two));
    }
    SECTION("a ghost of this rank must be a periodic image") {
        owner[12] = 0;
        require_refused(f, two,
                        "ghost 12 (frame index 212) is owned by this rank (0) but is not "
                        "marked periodic");
        periodic[12] = 1;
        REQUIRE_NOTHROW(validate(f, two));
        two.rank = 1; // from rank 1 the others are its own
        require_refused(f, two, "ghost 0 (frame index 200) is owned by this rank (1)");
    }
    SECTION("periodic flags are 0 or 1") {
        periodic[7] = 2;
        require_refused(f, two,
                        "array 'ghost_periodic' is 2 at ghost 7 (frame index 207), "
                        "must be 0 or 1");
    }
    SECTION("owner and index go together, in integer types") {
        f.ghost_owner_index = {};
        require_refused(f, two,
                        "array 'ghost_owner_index' is null but array 'ghost_owner' is "
                        "given; give both or neither");
        f.ghost_owner_index = ArrayView::of(index.data());
        std::vector<float> as_float(16, 1.0f);
        f.ghost_owner = ArrayView::of(as_float.data());
        require_refused(f, two, "array 'ghost_owner' must hold int32 values, not float32");
        f.ghost_owner = ArrayView::of(index.data());
        require_refused(f, two, "array 'ghost_owner' must hold int32 values, not int64");
    }
    SECTION("flags alone need no owners; without ghosts the arrays are ignored") {
        f.ghost_owner = f.ghost_owner_index = {};
        periodic[1] = 1;
        REQUIRE_NOTHROW(validate(f));
        f.ghost_count = 0;
        f.ghost_owner_index = ArrayView::of(index.data());
        periodic[2] = 9;
        REQUIRE_NOTHROW(validate(f));
    }
    SECTION("lengths are finite and >= 0") {
        f.ghost_width = -1.0;
        require_refused(f, two, "ghost_width is -1, must be finite and >= 0 (length units");
        f.ghost_width = 0.0;
        f.neighbour_radius_h = std::numeric_limits<double>::infinity();
        require_refused(f, two, "neighbour_radius_h is inf, must be finite and >= 0");
        ValidateOptions named = two;
        named.array_prefix = "frame->";
        require_refused(f, named, "frame->neighbour_radius is inf");
    }
    SECTION("an image at the exact position of an owned particle is still a second copy") {
        periodic.assign(16, 1);
        b.pos[3 * 200 + 0] = b.pos[3 * 17 + 0];
        b.pos[3 * 200 + 1] = b.pos[3 * 17 + 1];
        b.pos[3 * 200 + 2] = b.pos[3 * 17 + 2];
        require_refused(f, two, "ghost at index 200 has the exact position of owned particle 17");
    }
    SECTION("options outside a communicator") {
        two.rank = 2;
        require_refused(f, two, "ValidateOptions: rank 2 of 2 ranks");
    }
}

TEST_CASE("validation of how the lists were built: half, self, radius", "[core][frame][issue9]") {
    Block b(216 - 36); // the top layer are ghosts
    auto all = [](std::size_t, std::size_t) { return true; };
    auto upper = [](std::size_t i, std::size_t j) { return j > i; };
    b.rows(1.25, all);
    REQUIRE_NOTHROW(validate(b.frame()));

    SECTION("lists built for too small a radius are refused before any sampling") {
        ParticleFrame f = b.frame();
        f.neighbour_radius_h = 1.0;
        require_refused(f, {}, "the neighbour lists were built for 1 h, fluidray needs 1.25 h");
        f.neighbour_radius_h = 1.25;
        REQUIRE_NOTHROW(validate(f));
        f.neighbour_radius_h = 2.0; // wider: fine (filtered by distance)
        REQUIRE_NOTHROW(validate(f));
    }
    SECTION("a half list must say so; then its pairs count in both rows") {
        b.rows(1.25, upper);
        ParticleFrame f = b.frame();
        require_refused(f, {},
                        "(a half list, each pair once? rows need both directions, or set "
                        "neighbour_half)");
        f.neighbour_half = true;
        REQUIRE_NOTHROW(validate(f));
    }
    SECTION("a half list missing a pair in both rows") {
        b.rows(1.25, [](std::size_t i, std::size_t j) { return j > i && !(i == 40 && j == 41); });
        ParticleFrame f = b.frame();
        f.neighbour_half = true;
        require_refused(f, {},
                        "the row of particle 41 misses particle 40 at distance 0.4 h_i, "
                        "and no other row lists the pair");
    }
    SECTION("a full list that claims to be half") {
        ParticleFrame f = b.frame();
        f.neighbour_half = true;
        require_refused(f, {},
                        "particles 0 and 1 list each other, but neighbour_half says each "
                        "pair is in one of its two rows only");
    }
    SECTION("self entries are fine either way") {
        b.rows(1.25, all);
        std::vector<int32_t> off{0}, idx;
        for (std::size_t i = 0; i < b.owned; ++i) {
            idx.push_back(static_cast<int32_t>(i));
            idx.insert(idx.end(), b.idx.begin() + b.off[i], b.idx.begin() + b.off[i + 1]);
            off.push_back(static_cast<int32_t>(idx.size()));
        }
        ParticleFrame f = b.frame();
        f.neighbour_offsets = ArrayView::of(off.data());
        f.neighbour_indices = ArrayView::of(idx.data());
        REQUIRE_NOTHROW(validate(f));
        f.neighbour_self = true;
        REQUIRE_NOTHROW(validate(f));
    }
}
