// Boundary classification and thick-boundary marking in a single neighbourhood pass.
#include "preprocess/boundary.hpp"
#include <algorithm>
#include <cmath>

namespace fluidray::detail {

namespace {

// The pass itself; with solver kinds the centre of mass is not needed.
template <bool kCentreOfMass>
void classify_pass(Workspace& ws, const NeighbourSearch& search, const PreprocessConfig& config,
                   std::vector<uint8_t>& thick) {
    const std::size_t n = ws.size();
    const double rq = std::max(1.0, config.r_boundary);
    const double rb = config.r_boundary;
    const auto iso_n = static_cast<uint32_t>(std::max(0, config.isolated_neighbours));
    const auto inner = static_cast<int32_t>(Kind::Inner);
    const auto isolated = static_cast<int32_t>(Kind::Isolated);
    const auto free_surface = static_cast<int32_t>(Kind::FreeSurface);
    uint8_t* flag = thick.data();

#pragma omp parallel
    {
        // Particles within r_b h_i, kept until we know whether i is a boundary particle.
        std::vector<uint32_t> near;
        near.reserve(256);
#pragma omp for schedule(dynamic, 256)
        for (int64_t ii = 0; ii < static_cast<int64_t>(n); ++ii) {
            const auto i = static_cast<uint32_t>(ii);
            const double hi = ws.h[i];
            const double h2 = hi * hi, rb2 = (rb * hi) * (rb * hi);
            const Eigen::Vector3d xi = ws.x[i];
            uint32_t count = 0;
            Eigen::Vector3d sum = Eigen::Vector3d::Zero();
            double spread = 0.0; // sum of squared distances of the neighbours within h_i
            near.clear();
            if (!kCentreOfMass && !is_boundary_kind(ws.kind[i]) && rb <= 1.0) {
                // A solver-inner particle only needs to know whether N_i reaches the isolated
                // threshold: stop counting there (N_i is then stored as that lower bound).
                search.for_each_within_until_centre_first(i, hi, [&](uint32_t j, double) {
                    count += j != i;
                    return count >= iso_n && iso_n > 0;
                });
                ws.neighbours_h[i] = count;
                if (count < iso_n) {
                    // Isolated after all: collect the particles it makes thick.
                    search.for_each_within(i, rb * hi,
                                           [&](uint32_t j, double) { near.push_back(j); });
                    ws.kind[i] = isolated;
                    for (uint32_t j : near)
                        __atomic_store_n(&flag[j], uint8_t(1), __ATOMIC_RELAXED);
                }
                continue;
            }
            // The particles within r_b h_i kept without a branch (about half of those within
            // h_i, unpredictably): each is written, and counted when within r_b h_i.
            std::size_t kept = 0;
            search.for_each_within(i, rq * hi, [&](uint32_t j, double d2) {
                if (kept == near.size()) near.resize(2 * kept + 64);
                near[kept] = j;
                kept += d2 <= rb2;
                if (j == i || d2 > h2) return;
                ++count;
                if (kCentreOfMass) sum += ws.x[j] - xi, spread += d2;
            });
            near.resize(kept);
            ws.neighbours_h[i] = count;
            int32_t k = ws.kind[i];
            if (count < iso_n || count == 0) {
                k = count < iso_n ? isolated : free_surface;
            } else if (kCentreOfMass) {
                // Centre-of-mass rule: offset of the neighbours' mean from x_i, units of h_i.
                // A neighbourhood narrower than that threshold (all particles at one point)
                // cannot show an offset, and encloses nothing: surface, not inner.
                const double offset = (sum / static_cast<double>(count)).norm();
                const double limit = config.com_offset * hi;
                const bool narrow = spread <= limit * limit * static_cast<double>(count);
                k = offset > limit || narrow ? free_surface : inner;
            }
            ws.kind[i] = k;
            if (is_boundary_kind(k))
                for (uint32_t j : near)
                    __atomic_store_n(&flag[j], uint8_t(1), __ATOMIC_RELAXED);
        }
    }
}

} // namespace

BoundaryCounts classify_boundary(Workspace& ws, const NeighbourSearch& search,
                                 bool kinds_from_solver, const PreprocessConfig& config,
                                 std::vector<uint8_t>& thick) {
    const std::size_t n = ws.size();
    ws.neighbours_h.assign(n, 0);
    thick.assign(n, 0);
    const auto isolated = static_cast<int32_t>(Kind::Isolated);
    if (kinds_from_solver)
        classify_pass<false>(ws, search, config, thick);
    else
        classify_pass<true>(ws, search, config, thick);

    BoundaryCounts c;
    for (std::size_t i = 0; i < n; ++i) {
        c.boundary += is_boundary_kind(ws.kind[i]);
        c.isolated += ws.kind[i] == isolated;
        c.thick += thick[i];
    }
    return c;
}

} // namespace fluidray::detail
