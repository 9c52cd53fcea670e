// The solver's lists as solvers build them (half lists, self entries, lists of exactly the
// needed radius) and periodic images among its ghosts, on one rank: each gives the model of
// the plain case bit for bit (docs/ABI.md, "Ghosts and neighbour lists").
#include "core/periodic.hpp"
#include "fluidray/error.hpp"
#include "fluidray/generate.hpp"
#include "fluidray/preprocess.hpp"
#include "oracles.hpp"
#include "preprocess/hooks.hpp"
#include "preprocess/rows.hpp"
#include "model_compare.hpp"
#include <catch2/catch.hpp>
#include <functional>

using namespace fluidray;

namespace {

// A solver's rank: the particles of a dam break below its mean x owned, the next 3 h beyond
// as its ghosts (a halo as wide as fluidray asks), then optionally periodic images.
struct Rank {
    ParticleData data;
    std::size_t owned = 0, ghosts = 0;
    std::vector<int32_t> periodic; // per ghost

    void add(const ParticleData& d, std::size_t i, double dz = 0.0) {
        for (int c = 0; c < 3; ++c) {
            data.position.push_back(d.position[3 * i + c] + (c == 2 ? dz : 0.0));
            data.velocity.push_back(d.velocity[3 * i + c]);
        }
        data.smoothing_length.push_back(d.smoothing_length[i]);
        data.kind.push_back(d.kind[i]);
        data.attributes[0].push_back(d.attributes[0][i]);
    }
    ParticleFrame frame() const {
        ParticleFrame f = data.frame();
        f.count = owned;
        f.ghost_count = ghosts;
        if (!periodic.empty()) f.ghost_periodic = ArrayView::of(periodic.data());
        return f;
    }
    std::vector<Eigen::Vector3d> positions() const {
        std::vector<Eigen::Vector3d> x(data.smoothing_length.size());
        for (std::size_t i = 0; i < x.size(); ++i)
            x[i] = {data.position[3 * i], data.position[3 * i + 1], data.position[3 * i + 2]};
        return x;
    }
};

// With `images`, the particles within 3 h of the tank's z faces also appear shifted by the
// period in z, as a solver periodic in z keeps them, after every second real ghost.
Rank split_dam_break(uint64_t seed, bool images) {
    const ParticleData d = generate_dam_break(12000, seed);
    const std::size_t n = d.count();
    double split = 0.0, z_lo = 1e300, z_hi = -1e300;
    for (std::size_t i = 0; i < n; ++i) {
        split += d.position[3 * i] / static_cast<double>(n);
        z_lo = std::min(z_lo, d.position[3 * i + 2]);
        z_hi = std::max(z_hi, d.position[3 * i + 2]);
    }
    const double period = z_hi - z_lo + 0.4;
    Rank r;
    r.data.attribute_names = d.attribute_names;
    r.data.attributes.resize(1);
    std::vector<std::size_t> ghosts, shifted;
    std::vector<double> shift;
    for (std::size_t i = 0; i < n; ++i) {
        const double x = d.position[3 * i], z = d.position[3 * i + 2];
        if (x < split) {
            r.add(d, i);
            ++r.owned;
        } else if (x < split + 3.0) {
            ghosts.push_back(i);
        }
        if (images && x < split + 3.0 && (z < z_lo + 3.0 || z > z_hi - 3.0)) {
            shifted.push_back(i);
            shift.push_back(z < z_lo + 3.0 ? period : -period);
        }
    }
    std::size_t next_image = 0;
    for (std::size_t g = 0; g < ghosts.size(); ++g) {
        r.add(d, ghosts[g]);
        r.periodic.push_back(0);
        if (g % 2 == 1 && next_image < shifted.size()) {
            r.add(d, shifted[next_image], shift[next_image]);
            r.periodic.push_back(1);
            ++next_image;
        }
    }
    for (; next_image < shifted.size(); ++next_image) {
        r.add(d, shifted[next_image], shift[next_image]);
        r.periodic.push_back(1);
    }
    r.ghosts = r.periodic.size();
    if (!images) r.periodic.clear();
    return r;
}

// CSR rows of the owned particles: every particle within radius_h * h_i, ascending (the
// test's own exact search, oracles.hpp), entries kept by `keep(i, j)`.
struct Lists {
    std::vector<int64_t> offsets{0};
    std::vector<int32_t> indices;
    void attach(ParticleFrame& f) const {
        f.neighbour_offsets = ArrayView::of(offsets.data());
        f.neighbour_indices = ArrayView::of(indices.data());
    }
};

Lists rows_within(const Rank& r, double radius_h,
                  const std::function<bool(std::size_t, std::size_t)>& keep) {
    const std::vector<Eigen::Vector3d> x = r.positions();
    std::vector<double> radius(x.size());
    for (std::size_t i = 0; i < x.size(); ++i)
        radius[i] = radius_h * r.data.smoothing_length[i];
    const std::vector<std::vector<uint32_t>> rows = oracle::all_within(x, radius);
    Lists l;
    for (std::size_t i = 0; i < r.owned; ++i) {
        for (uint32_t j : rows[i])
            if (keep(i, j)) l.indices.push_back(static_cast<int32_t>(j));
        l.offsets.push_back(static_cast<int64_t>(l.indices.size()));
    }
    return l;
}

const auto all = [](std::size_t, std::size_t) { return true; };
const auto others = [](std::size_t i, std::size_t j) { return i != j; };
const auto upper = [](std::size_t i, std::size_t j) { return j > i; };
const auto upper_and_self = [](std::size_t i, std::size_t j) { return j >= i; };

PreprocessConfig with_speed() {
    PreprocessConfig c;
    c.attribute = "speed";
    return c;
}

} // namespace

TEST_CASE("lists: a half list is expanded into the full rows, and gives their model bit for bit",
          "[preprocess][lists][issue9]") {
    const uint64_t seed = 41;
    INFO("seed " << seed);
    const Rank r = split_dam_break(seed, false);
    const Lists full = rows_within(r, 1.25, others), half = rows_within(r, 1.25, upper);
    REQUIRE(half.indices.size() < full.indices.size()); // owned-ghost pairs are in both
    ParticleFrame f_full = r.frame(), f_half = r.frame();
    full.attach(f_full);
    half.attach(f_half);
    f_half.neighbour_half = true;
    REQUIRE_NOTHROW(validate(f_half));

    // The expansion is the sorted full list without self entries, row by row.
    const detail::SolverRows rows(f_half);
    REQUIRE(rows.expanded());
    for (std::size_t i = 0; i <= r.owned; ++i)
        REQUIRE(rows.offsets().get_int(i) == full.offsets[i]);
    for (std::size_t k = 0; k < full.indices.size(); ++k)
        REQUIRE(rows.indices().get_int(k) == full.indices[k]);

    const SurfaceModel a = preprocess(f_full, with_speed()), b = preprocess(f_half, with_speed());
    REQUIRE(b.stats.neighbours_from_solver);
    test::require_same_model(a, b);

    // With self entries in the half list too.
    const Lists half_self = rows_within(r, 1.25, upper_and_self);
    ParticleFrame f_half_self = r.frame();
    half_self.attach(f_half_self);
    f_half_self.neighbour_half = f_half_self.neighbour_self = true;
    test::require_same_model(a, preprocess(f_half_self, with_speed()));
}

TEST_CASE("lists: self entries and lists of exactly the needed radius change nothing",
          "[preprocess][lists][issue9]") {
    const uint64_t seed = 43;
    INFO("seed " << seed);
    const Rank r = split_dam_break(seed, false);
    ParticleFrame plain = r.frame(), self = r.frame(), wide = r.frame();
    const Lists l_plain = rows_within(r, 1.25, others), l_self = rows_within(r, 1.25, all),
                l_wide = rows_within(r, 1.6, others);
    l_plain.attach(plain);
    l_self.attach(self);
    l_wide.attach(wide);
    plain.neighbour_radius_h = 1.25; // exactly what fluidray needs
    self.neighbour_radius_h = 1.25;
    self.neighbour_self = true;
    wide.neighbour_radius_h = 1.6;
    const SurfaceModel m = preprocess(plain, with_speed());
    test::require_same_model(m, preprocess(self, with_speed()));
    // Wider rows are filtered by distance: the same particles in the same order remain.
    test::require_same_model(m, preprocess(wide, with_speed()));
}

TEST_CASE("lists: a half list with a pair in both rows is refused by the expansion",
          "[preprocess][lists][issue9]") {
    const Rank r = split_dam_break(47, false);
    Lists half = rows_within(r, 1.25, upper);
    // Row 1 lists 0 as well, so (0, 1) would count twice; validate() samples every row of a
    // small frame, the expansion sees it in any frame (here without validate()).
    const std::size_t j = static_cast<std::size_t>(half.indices[0]);
    REQUIRE(j < r.owned);
    half.indices.insert(half.indices.begin() + half.offsets[j], 0);
    for (std::size_t i = j + 1; i < half.offsets.size(); ++i)
        ++half.offsets[i];
    ParticleFrame f = r.frame();
    half.attach(f);
    f.neighbour_half = true;
    PreprocessConfig config;
    config.validated = true;
    try {
        preprocess(f, config);
        FAIL("a pair in both rows of a half list was accepted");
    } catch (const Error& e) {
        INFO(e.what());
        REQUIRE(e.stage() == Stage::Input);
        REQUIRE(e.message().find("particles 0 and " + std::to_string(j) + " list each other") !=
                std::string::npos);
    }
}

TEST_CASE("periodic images among the ghosts are left out: the model without them, bit for bit",
          "[preprocess][periodic][issue9]") {
    const uint64_t seed = 53;
    INFO("seed " << seed);
    const Rank with = split_dam_break(seed, true), without = split_dam_break(seed, false);
    const std::size_t images = with.ghosts - without.ghosts;
    INFO(images << " images among " << with.ghosts << " ghosts");
    REQUIRE(images > 500);
    const SurfaceModel plain = preprocess(without.frame(), with_speed());
    test::require_same_model(plain, preprocess(with.frame(), with_speed()));

    // With lists that list the images too (a half list: the remapping keeps it one).
    ParticleFrame f_with = with.frame(), f_without = without.frame();
    const Lists l_with = rows_within(with, 1.25, upper),
                l_without = rows_within(without, 1.25, upper);
    REQUIRE(l_with.indices.size() > l_without.indices.size());
    l_with.attach(f_with);
    l_without.attach(f_without);
    f_with.neighbour_half = f_without.neighbour_half = true;
    test::require_same_model(preprocess(f_without, with_speed()), preprocess(f_with, with_speed()));

    // The same ghosts not marked as images are neighbours: the kernels at the z faces change.
    ParticleFrame unmarked = with.frame();
    unmarked.ghost_periodic = {};
    const SurfaceModel open = preprocess(unmarked, with_speed());
    REQUIRE((open.source_index != plain.source_index || open.G != plain.G));
}

TEST_CASE("distributed preprocessing must be given frames without periodic images",
          "[preprocess][periodic][issue9]") {
    struct NoHooks final : detail::PreprocessHooks {
        void after_boundary(detail::Workspace&, std::vector<uint8_t>&) override {}
        void after_components(detail::Workspace&) override {}
        void after_smoothing(detail::Workspace&) override {}
        detail::ScalingCurve fit_scaling(const detail::Workspace&, const std::vector<uint64_t>&,
                                         const std::vector<double>&, const std::vector<double>&,
                                         const PreprocessConfig&) override {
            return {};
        }
        void after_kernels(detail::Workspace&) override {}
    } hooks;
    const Rank r = split_dam_break(59, true);
    PreprocessConfig config;
    config.validated = true;
    try {
        detail::preprocess_with(r.frame(), config, &hooks);
        FAIL("periodic images reached the distributed pipeline");
    } catch (const Error& e) {
        REQUIRE(e.stage() == Stage::Parallel);
        REQUIRE(e.message().find("FrameWithoutImages") != std::string::npos);
    }
}
