// neighbours.cpp — cell-list neighbour search of the mock solver: one grid per refinement level
// (cells sized for that level's h), so refined particles do not crowd the coarse cells.
#include "neighbours.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <utility>
#ifdef _OPENMP
#include <omp.h>
#endif

namespace fluidray::mock {
namespace {

// Particles of one refinement level sorted into cubic cells.
struct LevelGrid {
    double cell = 0.0;
    double h = 0.0; // largest h of the level
    int dims[3] = {1, 1, 1};
    std::vector<int32_t> start, sorted;

    int coord(double x, const double* lo, int a) const {
        return std::clamp(static_cast<int>(std::floor((x - lo[a]) / cell)), 0, dims[a] - 1);
    }
};

} // namespace

void build_neighbours(const std::vector<Particle>& parts, std::size_t owned, double skin,
                      NeighbourLists& out) {
    const std::size_t n = parts.size();
    out.offsets.assign(owned + 1, 0);
    out.indices.clear();
    if (owned == 0) return;
    double lo[3], hi[3];
    for (int a = 0; a < 3; ++a) {
        lo[a] = std::numeric_limits<double>::infinity();
        hi[a] = -lo[a];
    }
    int levels = 1;
    for (const Particle& p : parts) {
        for (int a = 0; a < 3; ++a) {
            lo[a] = std::min(lo[a], p.x[a]);
            hi[a] = std::max(hi[a], p.x[a]);
        }
        levels = std::max(levels, p.level + 1);
    }
    std::vector<LevelGrid> grids(static_cast<std::size_t>(levels));
    for (const Particle& p : parts) {
        LevelGrid& g = grids[static_cast<std::size_t>(p.level)];
        g.h = std::max(g.h, p.h);
        g.cell = std::max({g.cell, 2.0 * p.h + skin, 1.25 * p.h_vis + skin});
    }
    for (LevelGrid& g : grids) {
        if (g.cell <= 0.0) g.cell = 1.0; // an empty level
        for (int a = 0; a < 3; ++a)
            g.dims[a] =
                std::max(1, std::min(1 << 20, static_cast<int>((hi[a] - lo[a]) / g.cell) + 1));
        const std::size_t ncells = static_cast<std::size_t>(g.dims[0]) * g.dims[1] * g.dims[2];
        g.start.assign(ncells + 1, 0);
    }
    // Counting sort of each level's particles into its cells.
    std::vector<int32_t> cell_id(n);
    for (std::size_t i = 0; i < n; ++i) {
        const Particle& p = parts[i];
        LevelGrid& g = grids[static_cast<std::size_t>(p.level)];
        const std::size_t c = (static_cast<std::size_t>(g.coord(p.x[0], lo, 0)) * g.dims[1] +
                               g.coord(p.x[1], lo, 1)) *
                                  g.dims[2] +
                              g.coord(p.x[2], lo, 2);
        cell_id[i] = static_cast<int32_t>(c);
        ++g.start[c + 1];
    }
    std::vector<std::vector<int32_t>> fill(grids.size());
    for (std::size_t l = 0; l < grids.size(); ++l) {
        LevelGrid& g = grids[l];
        for (std::size_t c = 0; c + 1 < g.start.size(); ++c)
            g.start[c + 1] += g.start[c];
        g.sorted.resize(static_cast<std::size_t>(g.start.back()));
        fill[l].assign(g.start.begin(), g.start.end() - 1);
    }
    for (std::size_t i = 0; i < n; ++i) {
        const std::size_t l = static_cast<std::size_t>(parts[i].level);
        grids[l].sorted[static_cast<std::size_t>(fill[l][static_cast<std::size_t>(cell_id[i])]++)] =
            static_cast<int32_t>(i);
    }

    // One pass: each thread lists a contiguous block of rows into its own buffer, sorted by id.
    int threads = 1;
#ifdef _OPENMP
    threads = omp_get_max_threads();
#endif
    std::vector<std::vector<int32_t>> chunk(static_cast<std::size_t>(threads));
    std::vector<int32_t> counts(owned);
#pragma omp parallel num_threads(threads)
    {
        int t = 0;
#ifdef _OPENMP
        t = omp_get_thread_num();
#endif
        const std::size_t begin = owned * static_cast<std::size_t>(t) / threads;
        const std::size_t end = owned * static_cast<std::size_t>(t + 1) / threads;
        std::vector<int32_t>& buf = chunk[static_cast<std::size_t>(t)];
        std::vector<std::pair<int64_t, int32_t>> row;
        for (std::size_t i = begin; i < end; ++i) {
            const Particle& pi = parts[i];
            row.clear();
            for (const LevelGrid& g : grids) {
                const double reach = std::max(pi.h + g.h, 1.25 * pi.h_vis) + skin;
                const int span = std::max(1, static_cast<int>(std::ceil(reach / g.cell)));
                int c0[3], c1[3];
                for (int a = 0; a < 3; ++a) {
                    c0[a] = g.coord(pi.x[a] - reach, lo, a);
                    c1[a] =
                        std::min(g.coord(pi.x[a], lo, a) + span, g.coord(pi.x[a] + reach, lo, a));
                }
                for (int x = c0[0]; x <= c1[0]; ++x)
                    for (int y = c0[1]; y <= c1[1]; ++y) {
                        const std::size_t base =
                            (static_cast<std::size_t>(x) * g.dims[1] + y) * g.dims[2];
                        const int32_t s0 = g.start[base + static_cast<std::size_t>(c0[2])];
                        const int32_t s1 = g.start[base + static_cast<std::size_t>(c1[2]) + 1];
                        for (int32_t s = s0; s < s1; ++s) {
                            const std::size_t j =
                                static_cast<std::size_t>(g.sorted[static_cast<std::size_t>(s)]);
                            if (j == i) continue;
                            const Particle& pj = parts[j];
                            const double d[3] = {pi.x[0] - pj.x[0], pi.x[1] - pj.x[1],
                                                 pi.x[2] - pj.x[2]};
                            const double r = std::max(pi.h + pj.h, 1.25 * pi.h_vis) + skin;
                            if (d[0] * d[0] + d[1] * d[1] + d[2] * d[2] < r * r)
                                row.emplace_back(pj.id, static_cast<int32_t>(j));
                        }
                    }
            }
            std::sort(row.begin(), row.end());
            counts[i] = static_cast<int32_t>(row.size());
            for (const auto& e : row)
                buf.push_back(e.second);
        }
    }
    for (std::size_t i = 0; i < owned; ++i)
        out.offsets[i + 1] = out.offsets[i] + counts[i];
    out.indices.resize(static_cast<std::size_t>(out.offsets[owned]));
    std::size_t at = 0;
    for (const auto& buf : chunk) {
        std::copy(buf.begin(), buf.end(), out.indices.begin() + static_cast<std::ptrdiff_t>(at));
        at += buf.size();
    }
}

void half_lists(const std::vector<Particle>& parts, std::size_t owned, const NeighbourLists& full,
                NeighbourLists& out) {
    // The pairs row j lists but row i (the lower id) does not: the rows are not symmetric (a
    // coarse particle lists fine ones out to its own 1.25 h_vis).
    auto lower = [&](std::size_t i, std::size_t j) { return parts[i].id < parts[j].id; };
    std::vector<int32_t> extra_count(owned + 1, 0);
    for (std::size_t j = 0; j < owned; ++j)
        for (int32_t e = full.offsets[j]; e < full.offsets[j + 1]; ++e) {
            const std::size_t i = static_cast<std::size_t>(full.indices[e]);
            if (i < owned && lower(i, j)) ++extra_count[i + 1];
        }
    for (std::size_t i = 0; i < owned; ++i)
        extra_count[i + 1] += extra_count[i];
    std::vector<int32_t> extra(static_cast<std::size_t>(extra_count[owned]));
    std::vector<int32_t> fill(extra_count.begin(), extra_count.end() - 1);
    for (std::size_t j = 0; j < owned; ++j)
        for (int32_t e = full.offsets[j]; e < full.offsets[j + 1]; ++e) {
            const std::size_t i = static_cast<std::size_t>(full.indices[e]);
            if (i < owned && lower(i, j))
                extra[static_cast<std::size_t>(fill[i]++)] = static_cast<int32_t>(j);
        }
    out.offsets.assign(owned + 1, 0);
    out.indices.clear();
    std::vector<std::pair<int64_t, int32_t>> row;
    for (std::size_t i = 0; i < owned; ++i) {
        row.clear();
        for (int32_t e = full.offsets[i]; e < full.offsets[i + 1]; ++e) {
            const std::size_t j = static_cast<std::size_t>(full.indices[e]);
            if (j >= owned || lower(i, j)) row.emplace_back(parts[j].id, full.indices[e]);
        }
        for (int32_t e = extra_count[i]; e < extra_count[i + 1]; ++e)
            row.emplace_back(parts[static_cast<std::size_t>(extra[e])].id, extra[e]);
        std::sort(row.begin(), row.end());
        row.erase(std::unique(row.begin(), row.end()), row.end());
        for (const auto& e : row)
            out.indices.push_back(e.second);
        out.offsets[i + 1] = static_cast<int32_t>(out.indices.size());
    }
}

} // namespace fluidray::mock
