// A frame split over ranks the way an MPI particle solver holds it: each rank's owned particles
// and, when asked, its ghosts (every other rank's particle within a reach of an owned one, with
// owner rank and index or global ids, in a shuffled order), periodic images across the z faces
// (marked or not), and neighbour rows of the owned particles (full, or half: each pair once, a
// pair with a ghost in the owned particle's row). Shared by the distributed tests and bench/preprocess_ghosts.cpp.
#pragma once
#include "fluidray/error.hpp"
#include "fluidray/io.hpp"
#include "preprocess/grid.hpp"
#include <algorithm>
#include <cstdint>
#include <numeric>
#include <random>
#include <string>
#include <vector>

namespace fluidray::testing {

inline Eigen::Vector3d position_of(const ParticleData& d, std::size_t i) {
    return {d.position[3 * i], d.position[3 * i + 1], d.position[3 * i + 2]};
}

// The rank owning each particle of `all`: "slabs" along x, "curve" (equal runs along a Morton
// curve, as solvers with space-filling-curve domains split: each rank's bounding box reaches
// far beyond its particles), "scatter" (seeded, so that every rank's halo is nearly everything)
// or "onerank" (everything on the last rank).
inline std::vector<int> split_owners(const ParticleData& all, const std::string& split, int size,
                                     uint64_t seed) {
    const std::size_t n = all.count();
    std::vector<int> owner(n, size - 1);
    if (split == "onerank") return owner;
    if (split == "curve") {
        Eigen::Vector3d lo = Eigen::Vector3d::Constant(1e300), hi = -lo;
        for (std::size_t i = 0; i < n; ++i)
            lo = lo.cwiseMin(position_of(all, i)), hi = hi.cwiseMax(position_of(all, i));
        std::vector<std::pair<uint64_t, std::size_t>> key(n);
        for (std::size_t i = 0; i < n; ++i) {
            const Eigen::Vector3d t =
                (position_of(all, i) - lo).cwiseQuotient((hi - lo).cwiseMax(1e-300));
            uint64_t k = 0;
            for (int b = 20; b >= 0; --b)
                for (int c = 0; c < 3; ++c)
                    k = (k << 1) | ((static_cast<uint64_t>(t[c] * 2097151.0) >> b) & 1u);
            key[i] = {k, i};
        }
        std::sort(key.begin(), key.end());
        for (std::size_t r = 0; r < n; ++r)
            owner[key[r].second] = static_cast<int>(r * static_cast<std::size_t>(size) / n);
        return owner;
    }
    if (split == "scatter") {
        std::mt19937_64 rng(seed);
        for (std::size_t i = 0; i < n; ++i)
            owner[i] = static_cast<int>(rng() % static_cast<uint64_t>(size));
        return owner;
    }
    double lo = 1e300, hi = -1e300;
    for (std::size_t i = 0; i < n; ++i)
        lo = std::min(lo, all.position[3 * i]), hi = std::max(hi, all.position[3 * i]);
    for (std::size_t i = 0; i < n; ++i) {
        const int r = static_cast<int>((all.position[3 * i] - lo) / (hi - lo + 1e-12) * size);
        owner[i] = std::min(r, size - 1);
    }
    return owner;
}

// Particle indices of `all` owned by `rank`, ascending (the owner's index order).
inline std::vector<std::size_t> owned_by(const std::vector<int>& owner, int rank) {
    std::vector<std::size_t> mine;
    for (std::size_t i = 0; i < owner.size(); ++i)
        if (owner[i] == rank) mine.push_back(i);
    return mine;
}

// Appends particle i of `from` to `to` (every array), at `x`.
inline void append(ParticleData& to, const ParticleData& from, std::size_t i,
                   const Eigen::Vector3d& x) {
    for (int c = 0; c < 3; ++c)
        to.position.push_back(x[c]);
    if (!from.velocity.empty())
        for (int c = 0; c < 3; ++c)
            to.velocity.push_back(from.velocity[3 * i + c]);
    if (!from.smoothing_length.empty()) to.smoothing_length.push_back(from.smoothing_length[i]);
    if (!from.kind.empty()) to.kind.push_back(from.kind[i]);
    for (std::size_t a = 0; a < from.attributes.size(); ++a)
        to.attributes[a].push_back(from.attributes[a][i]);
}

// CSR rows of the particles `of` of `all` (row k for particle of[k]; all of them when empty):
// the others within radius_h * h_i, ascending indices of `all`; half: only those of higher
// index (each pair once).
struct Rows {
    std::vector<int64_t> offset{0};
    std::vector<int32_t> index;
};
inline Rows global_rows(const ParticleData& all, double radius_h, bool half,
                        std::vector<std::size_t> of = {}) {
    std::vector<Eigen::Vector3d> x(all.count());
    double h_sum = 0.0;
    for (std::size_t i = 0; i < x.size(); ++i)
        x[i] = position_of(all, i), h_sum += all.smoothing_length[i];
    const detail::HashGrid grid(x, h_sum / static_cast<double>(x.size()));
    if (of.empty()) {
        of.resize(x.size());
        std::iota(of.begin(), of.end(), std::size_t{0});
    }
    Rows rows;
    for (std::size_t i : of) {
        for (uint32_t j : grid.within(x[i], radius_h * all.smoothing_length[i]))
            if (j != i && (!half || j > i)) rows.index.push_back(static_cast<int32_t>(j));
        rows.offset.push_back(static_cast<int64_t>(rows.index.size()));
    }
    return rows;
}

enum class Lists { None, Full, Half };

struct SolverOptions {
    double ghost_reach = 0.0; // ghosts: every particle within this of an owned one; 0 = none
    double ghost_width = 0.0; // the width the frame claims (0 = unknown)
    bool periodic_z = false;  // periodic images across the z faces among the ghosts
    bool mark_periodic = true; // the images marked in ghost_periodic
    bool owners = true;        // ghost_owner / ghost_owner_index passed
    bool ids = false;          // particle_id passed: each particle's index in `all`
    Lists lists = Lists::None;
    double list_radius_h = 1.5; // the rows' radius, units of h_i
    uint64_t seed = 1;          // order of the ghosts
};

// One rank's frame: owned particles, then ghosts, in `data`.
struct SolverFrame {
    ParticleData data;
    std::size_t owned = 0;
    std::vector<int32_t> owner, owner_index, periodic; // per ghost
    std::vector<int64_t> id;                           // per particle, owned and ghosts
    std::vector<int64_t> offset;                       // rows of the owned particles
    std::vector<int32_t> index;
    SolverOptions options;

    ParticleFrame frame() const {
        ParticleFrame f = data.frame();
        f.count = owned;
        f.ghost_count = data.count() - owned;
        if (f.ghost_count > 0 && options.owners) {
            f.ghost_owner = ArrayView::of(owner.data());
            f.ghost_owner_index = ArrayView::of(owner_index.data());
        }
        if (f.ghost_count > 0 && options.periodic_z && options.mark_periodic)
            f.ghost_periodic = ArrayView::of(periodic.data());
        if (options.ids && !id.empty()) f.particle_id = ArrayView::of(id.data());
        f.ghost_width = options.ghost_width;
        if (options.lists != Lists::None) {
            static const int32_t none = 0;
            f.neighbour_offsets = ArrayView::of(offset.data());
            f.neighbour_indices = ArrayView::of(index.empty() ? &none : index.data());
            f.neighbour_half = options.lists == Lists::Half;
            f.neighbour_radius_h = options.list_radius_h;
        }
        return f;
    }
};

inline SolverFrame solver_frame(const ParticleData& all, const std::vector<int>& owner_of, int rank,
                                const SolverOptions& options) {
    SolverFrame sf;
    sf.options = options;
    sf.data.attribute_names = all.attribute_names;
    sf.data.attributes.resize(all.attributes.size());
    const std::size_t n = all.count();
    std::vector<std::size_t> index_in_owner(n);
    {
        std::vector<std::size_t> next(
            owner_of.empty()
                ? 0
                : 1 + static_cast<std::size_t>(*std::max_element(owner_of.begin(), owner_of.end())),
            0);
        for (std::size_t i = 0; i < n; ++i)
            index_in_owner[i] = next[static_cast<std::size_t>(owner_of[i])]++;
    }
    const std::vector<std::size_t> mine = owned_by(owner_of, rank);
    sf.owned = mine.size();
    for (std::size_t i : mine) {
        append(sf.data, all, i, position_of(all, i));
        sf.id.push_back(static_cast<int64_t>(i));
    }

    // Ghosts: (global index, position, periodic), found against a grid of the owned particles.
    struct Ghost {
        std::size_t global;
        Eigen::Vector3d x;
        int32_t periodic;
    };
    std::vector<Ghost> ghosts;
    if (options.ghost_reach > 0.0 && !mine.empty()) {
        std::vector<Eigen::Vector3d> ox;
        for (std::size_t i : mine)
            ox.push_back(position_of(all, i));
        const detail::HashGrid grid(ox, options.ghost_reach);
        auto near = [&](const Eigen::Vector3d& x) {
            return grid.for_each_within_until(x, options.ghost_reach,
                                              [](uint32_t, double) { return true; });
        };
        double zlo = 1e300, zhi = -1e300, h_max = 0.0;
        for (std::size_t i = 0; i < n; ++i) {
            zlo = std::min(zlo, all.position[3 * i + 2]),
            zhi = std::max(zhi, all.position[3 * i + 2]);
            h_max = std::max(h_max, all.smoothing_length[i]);
        }
        const double period = zhi - zlo + 0.4 * h_max; // one lattice step across the face
        for (std::size_t i = 0; i < n; ++i) {
            const Eigen::Vector3d x = position_of(all, i);
            if (owner_of[i] != rank && near(x)) ghosts.push_back({i, x, 0});
            if (!options.periodic_z) continue;
            for (double shift : {period, -period}) {
                const Eigen::Vector3d y = x + Eigen::Vector3d(0, 0, shift);
                if (near(y)) ghosts.push_back({i, y, 1});
            }
        }
        std::mt19937_64 rng(options.seed + static_cast<uint64_t>(rank));
        std::shuffle(ghosts.begin(), ghosts.end(), rng);
    }
    std::vector<int32_t> ghost_slot(n, -1); // frame index of the non-image ghost of a particle
    for (const Ghost& g : ghosts) {
        if (!g.periodic) ghost_slot[g.global] = static_cast<int32_t>(sf.data.count());
        append(sf.data, all, g.global, g.x);
        sf.id.push_back(static_cast<int64_t>(g.global));
        sf.owner.push_back(owner_of[g.global]);
        sf.owner_index.push_back(static_cast<int32_t>(index_in_owner[g.global]));
        sf.periodic.push_back(g.periodic);
    }

    if (options.lists == Lists::None || mine.empty()) return sf;
    const Rows rows = global_rows(all, options.list_radius_h, false, mine);
    // Rows: the global row in its order; with periodic images, the images within the radius
    // after it (a periodic solver lists them; fluidray leaves them out).
    std::vector<Eigen::Vector3d> images;
    std::vector<int32_t> image_at;
    for (std::size_t g = 0; g < ghosts.size(); ++g)
        if (ghosts[g].periodic)
            images.push_back(ghosts[g].x), image_at.push_back(static_cast<int32_t>(sf.owned + g));
    const detail::HashGrid image_grid =
        images.empty() ? detail::HashGrid() : detail::HashGrid(images, options.ghost_reach);
    sf.offset.push_back(0);
    for (std::size_t k = 0; k < mine.size(); ++k) {
        const std::size_t i = mine[k];
        for (int64_t e = rows.offset[k]; e < rows.offset[k + 1]; ++e) {
            const auto j = static_cast<std::size_t>(rows.index[static_cast<std::size_t>(e)]);
            if (owner_of[j] == rank) {
                if (options.lists == Lists::Half && j < i) continue; // in row j
                sf.index.push_back(static_cast<int32_t>(index_in_owner[j]));
            } else {
                if (ghost_slot[j] < 0)
                    throw Error(Stage::Input, "test setup: the ghosts do not reach the rows");
                sf.index.push_back(ghost_slot[j]);
            }
        }
        if (!images.empty())
            for (uint32_t m : image_grid.within(position_of(all, i),
                                                options.list_radius_h * all.smoothing_length[i]))
                sf.index.push_back(image_at[m]);
        sf.offset.push_back(static_cast<int64_t>(sf.index.size()));
    }
    return sf;
}

} // namespace fluidray::testing
