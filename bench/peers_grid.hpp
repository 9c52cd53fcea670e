// peers_grid.hpp — bench_peers' Yu & Turk baseline: fluidray's own field phi (eq. 1, the thick
// kernels only) sampled on a sparse OpenVDB grid in a narrow band around phi = iso, and the
// iso-surface extracted with openvdb::tools::volumeToMesh.
//
// Splatting every kernel at the fine spacing costs ~1e10 kernel evaluations, so the band is
// found coarse to fine: at the top level (spacing <= top_spacing) every cell that a kernel's
// AABB overlaps is sampled; a cell is kept when its corners straddle iso, or they are all
// outside and it holds a kernel centre (a sheet or drop thinner than the cell); the kept cells
// are dilated by one cell (a feature thinner than a cell between two kept ones, near a kept one)
// and split into 8 children, and so on down
// to the requested spacing, where the corners of the candidate cells are the grid's values.
// Values are iso - phi (negative inside, as OpenVDB's level sets); the grid's background is
// outside, and the polygons of cells that reach beyond the band are dropped.
#pragma once
#include "fluidray/model.hpp"
#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <omp.h>
#include <openvdb/openvdb.h>
#include <openvdb/tools/Morphology.h>
#include <openvdb/tools/VolumeToMesh.h>
#include <openvdb/tree/LeafManager.h>
#include <vector>

namespace peers {

// The thick kernels binned by centre on a uniform grid; a query box is widened by the largest
// AABB half extent so that every kernel whose AABB meets the box is visited.
class KernelBins {
  public:
    KernelBins(const fluidray::SurfaceModel& m, float cell) : m_(m), cell_(cell) {
        const std::size_t n = m.thick_count();
        for (std::size_t i = 0; i < n; ++i) {
            lo_ = lo_.cwiseMin(m.centre[i]);
            hi_ = hi_.cwiseMax(m.centre[i]);
            reach_ = reach_.cwiseMax((m.bounds[i].hi - m.centre[i])
                                         .cwiseMax(m.centre[i] - m.bounds[i].lo));
        }
        if (n == 0) lo_ = hi_ = Eigen::Vector3f::Zero();
        for (int a = 0; a < 3; ++a)
            dim_[a] = std::max(1, int(std::floor((hi_[a] - lo_[a]) / cell_)) + 1);
        start_.assign(std::size_t(dim_[0]) * dim_[1] * dim_[2] + 1, 0);
        std::vector<uint32_t> bin(n);
        for (std::size_t i = 0; i < n; ++i) {
            bin[i] = uint32_t(index(coord(m.centre[i])));
            ++start_[bin[i] + 1];
        }
        for (std::size_t b = 1; b < start_.size(); ++b)
            start_[b] += start_[b - 1];
        items_.resize(n);
        std::vector<uint32_t> fill(start_.begin(), start_.end() - 1);
        for (std::size_t i = 0; i < n; ++i)
            items_[fill[bin[i]]++] = uint32_t(i);
    }

    // Indices of the kernels whose AABB meets [lo, hi] (model coordinates), appended to out.
    void gather(const Eigen::Vector3f& lo, const Eigen::Vector3f& hi,
                std::vector<uint32_t>& out) const {
        const Eigen::Vector3i a = coord(lo - reach_), b = coord(hi + reach_);
        for (int z = a.z(); z <= b.z(); ++z)
            for (int y = a.y(); y <= b.y(); ++y)
                for (int x = a.x(); x <= b.x(); ++x) {
                    const std::size_t c = index({x, y, z});
                    for (uint32_t k = start_[c]; k < start_[c + 1]; ++k) {
                        const fluidray::AABB& B = m_.bounds[items_[k]];
                        if ((B.lo.array() <= hi.array()).all() && (B.hi.array() >= lo.array()).all())
                            out.push_back(items_[k]);
                    }
                }
    }

    std::size_t bytes() const { return (start_.capacity() + items_.capacity()) * 4; }

  private:
    Eigen::Vector3i coord(const Eigen::Vector3f& p) const {
        Eigen::Vector3i c;
        for (int a = 0; a < 3; ++a)
            c[a] = std::clamp(int(std::floor((p[a] - lo_[a]) / cell_)), 0, dim_[a] - 1);
        return c;
    }
    std::size_t index(const Eigen::Vector3i& c) const {
        return (std::size_t(c.z()) * dim_[1] + c.y()) * dim_[0] + c.x();
    }
    const fluidray::SurfaceModel& m_;
    float cell_;
    Eigen::Vector3f lo_{Eigen::Vector3f::Constant(1e30f)}, hi_{Eigen::Vector3f::Constant(-1e30f)};
    Eigen::Vector3f reach_{Eigen::Vector3f::Zero()};
    int dim_[3] = {1, 1, 1};
    std::vector<uint32_t> start_, items_;
};

// phi at x from the candidate kernels `ids` (eq. 1), in float as the renderer's fast path.
inline float field_at(const fluidray::SurfaceModel& m, const std::vector<uint32_t>& ids,
                      const Eigen::Vector3f& x) {
    float phi = 0.0f;
    for (uint32_t i : ids) {
        const fluidray::AABB& B = m.bounds[i];
        if ((x.array() < B.lo.array()).any() || (x.array() > B.hi.array()).any()) continue;
        const float q = (m.G[i] * (x - m.centre[i])).norm();
        if (q < 1.0f) phi += m.coeff[i] * float(fluidray::kernel_profile(q));
    }
    return phi;
}

// phi at one point through the bins (for the check against field_brute_force).
inline float field_at(const fluidray::SurfaceModel& m, const KernelBins& bins,
                      const Eigen::Vector3f& x) {
    std::vector<uint32_t> ids;
    bins.gather(x, x, ids);
    return field_at(m, ids, x);
}

struct BandLevel {
    double spacing = 0;     // model units
    std::size_t nodes = 0;  // phi evaluations at this level
    std::size_t kept = 0;   // cells kept (before dilation)
};

struct FieldMesh {
    std::vector<Eigen::Vector3f> vertices; // model coordinates
    std::vector<uint32_t> indices;
    std::vector<BandLevel> levels;         // top first
    std::size_t grid_bytes = 0;            // the finest FloatGrid (openvdb memUsage)
    std::size_t bins_bytes = 0;
    std::size_t peak_level_bytes = 0;      // largest grid + mask of any level
    std::size_t dropped_points = 0;        // in cells the band does not hold (see mesh_field)
    double sample_s = 0, mesh_s = 0;       // wall
};

namespace detail {

using openvdb::Coord;
using openvdb::CoordBBox;
using MaskTree = openvdb::MaskTree;
using FloatTree = openvdb::FloatTree;

// The union of per-thread masks built by body(thread_tree, i) for i in [0, n).
template <class F> MaskTree::Ptr parallel_mask(std::size_t n, F&& body) {
    const int T = omp_get_max_threads();
    std::vector<MaskTree::Ptr> part(T);
    for (auto& p : part)
        p = std::make_shared<MaskTree>();
#pragma omp parallel for schedule(dynamic, 1024)
    for (std::ptrdiff_t i = 0; i < std::ptrdiff_t(n); ++i)
        body(*part[omp_get_thread_num()], std::size_t(i));
    for (int t = 1; t < T; ++t)
        part[0]->topologyUnion(*part[t]);
    return part[0];
}

// iso - phi at every active voxel of `nodes` (voxel ijk at model point ijk * s), kernels gathered
// per block of b^3 voxels so that a block's candidate list stays short.
inline void evaluate(const fluidray::SurfaceModel& m, const KernelBins& bins, FloatTree& nodes,
                     double s, int b) {
    openvdb::tree::LeafManager<FloatTree> leaves(nodes);
    const std::size_t blocks_per_leaf = std::size_t(512 / (b * b * b));
#pragma omp parallel
    {
        std::vector<uint32_t> ids;
#pragma omp for schedule(dynamic, 4)
        for (std::ptrdiff_t w = 0; w < std::ptrdiff_t(leaves.leafCount() * blocks_per_leaf); ++w) {
            auto& leaf = leaves.leaf(std::size_t(w) / blocks_per_leaf);
            const int blk = int(std::size_t(w) % blocks_per_leaf), per = 8 / b;
            const Coord o = leaf.origin() +
                            Coord(b * (blk % per), b * ((blk / per) % per), b * (blk / (per * per)));
            bool any = false;
            for (int z = 0; z < b && !any; ++z)
                for (int y = 0; y < b && !any; ++y)
                    for (int x = 0; x < b && !any; ++x)
                        any = leaf.isValueOn(o + Coord(x, y, z));
            if (!any) continue;
            const Eigen::Vector3f lo = Eigen::Vector3f(o.x(), o.y(), o.z()) * float(s);
            ids.clear();
            bins.gather(lo, lo + Eigen::Vector3f::Constant(float((b - 1) * s)), ids);
            for (int z = 0; z < b; ++z)
                for (int y = 0; y < b; ++y)
                    for (int x = 0; x < b; ++x) {
                        const Coord c = o + Coord(x, y, z);
                        if (!leaf.isValueOn(c)) continue;
                        const Eigen::Vector3f p = Eigen::Vector3f(c.x(), c.y(), c.z()) * float(s);
                        leaf.setValueOnly(c, m.iso - field_at(m, ids, p));
                    }
        }
    }
}

} // namespace detail

// The iso-surface of the model's thick-kernel field at grid spacing dx (model units), the band
// found from top_spacing (model units, >= dx) down. Threads: OpenMP's (sampling), TBB's (meshing).
inline FieldMesh mesh_field(const fluidray::SurfaceModel& m, double dx, double top_spacing) {
    using namespace detail;
    openvdb::initialize();
    FieldMesh out;
    const double t0 = omp_get_wtime();
    const KernelBins bins(m, 0.5f * m.h_avg);
    out.bins_bytes = bins.bytes();
    int L = 0;
    while (dx * double(2 << L) <= top_spacing * (1 + 1e-9))
        ++L;
    const double sT = dx * double(1 << L);
    auto cell_of = [](const Eigen::Vector3f& p, double s) {
        return Coord(int(std::floor(p.x() / s)), int(std::floor(p.y() / s)),
                     int(std::floor(p.z() / s)));
    };
    // Top level: every cell a kernel's AABB overlaps.
    MaskTree::Ptr cand = parallel_mask(m.thick_count(), [&](MaskTree& t, std::size_t i) {
        t.sparseFill(CoordBBox(cell_of(m.bounds[i].lo, sT), cell_of(m.bounds[i].hi, sT)), true,
                     true);
    });
    cand->voxelizeActiveTiles();
    openvdb::FloatGrid::Ptr grid;
    for (int l = L; l >= 0; --l) {
        const double s = dx * double(1 << l);
        // The corners of the candidate cells (ijk .. ijk + 1).
        grid = openvdb::FloatGrid::create(m.iso); // background iso - 0: outside
        FloatTree& nodes = grid->tree();
        nodes.topologyUnion(*cand);
        openvdb::tools::dilateActiveValues(nodes, 1, openvdb::tools::NN_FACE_EDGE_VERTEX,
                                           openvdb::tools::IGNORE_TILES);
        const int b =
            std::clamp(int(std::pow(2.0, std::floor(std::log2(0.4 * m.h_avg / s)))), 1, 8);
        evaluate(m, bins, nodes, s, b);
        BandLevel lv;
        lv.spacing = s;
        lv.nodes = nodes.activeVoxelCount();
        out.peak_level_bytes =
            std::max(out.peak_level_bytes, std::size_t(nodes.memUsage() + cand->memUsage()));
        if (l == 0) {
            out.levels.push_back(lv);
            break;
        }
        // Keep the straddling cells, and those with every corner outside that hold a kernel
        // centre (a sheet or drop thinner than the cell).
        const MaskTree::Ptr centres =
            parallel_mask(m.thick_count(), [&](MaskTree& t, std::size_t i) {
                t.setValueOn(cell_of(m.centre[i], s));
            });
        openvdb::tree::LeafManager<MaskTree> cl(*cand);
        std::vector<std::size_t> kept(cl.leafCount(), 0);
#pragma omp parallel
        {
            openvdb::tree::ValueAccessor<const FloatTree> acc(nodes);
            openvdb::tree::ValueAccessor<const MaskTree> cen(*centres);
#pragma omp for schedule(dynamic, 16)
            for (std::ptrdiff_t li = 0; li < std::ptrdiff_t(cl.leafCount()); ++li) {
                auto& leaf = cl.leaf(std::size_t(li));
                for (auto it = leaf.beginValueOn(); it; ++it) {
                    const Coord c = it.getCoord();
                    bool in = false, outside = false;
                    for (int k = 0; k < 8; ++k) {
                        const float v = acc.getValue(c + Coord(k & 1, (k >> 1) & 1, k >> 2));
                        (v < 0.0f ? in : outside) = true;
                    }
                    if ((in && outside) || (!in && cen.isValueOn(c)))
                        ++kept[std::size_t(li)];
                    else
                        leaf.setValueOff(it.pos());
                }
            }
        }
        for (std::size_t k : kept)
            lv.kept += k;
        out.levels.push_back(lv);
        cand->prune();
        openvdb::tools::dilateActiveValues(*cand, 1, openvdb::tools::NN_FACE_EDGE_VERTEX,
                                           openvdb::tools::IGNORE_TILES);
        std::vector<Coord> on;
        on.reserve(cand->activeVoxelCount());
        for (auto it = cand->cbeginValueOn(); it; ++it)
            on.push_back(it.getCoord());
        cand = parallel_mask(on.size(), [&](MaskTree& t, std::size_t i) {
            const Coord c(2 * on[i].x(), 2 * on[i].y(), 2 * on[i].z());
            for (int k = 0; k < 8; ++k)
                t.setValueOn(c + Coord(k & 1, (k >> 1) & 1, k >> 2));
        });
    }
    out.grid_bytes = grid->tree().memUsage();
    const double t1 = omp_get_wtime();
    out.sample_s = t1 - t0;

    grid->setTransform(openvdb::math::Transform::createLinearTransform(dx));
    std::vector<openvdb::Vec3s> points;
    std::vector<openvdb::Vec3I> tris;
    std::vector<openvdb::Vec4I> quads;
    openvdb::tools::volumeToMesh(*grid, points, tris, quads, 0.0, 0.0, true);
    // Each point lies in the cell whose edge crossings it averages. A cell with a corner outside
    // the band reads the background there (outside), so its crossings are not the field's: the
    // polygons with such a point are dropped (the band holds every cell that truly straddles).
    std::vector<uint8_t> good(points.size(), 0);
#pragma omp parallel
    {
        openvdb::tree::ValueAccessor<const FloatTree> acc(grid->tree());
#pragma omp for schedule(static)
        for (std::ptrdiff_t i = 0; i < std::ptrdiff_t(points.size()); ++i) {
            const openvdb::Vec3s& p = points[std::size_t(i)];
            for (int k = 0; k < 8 && !good[std::size_t(i)]; ++k) {
                Coord c;
                for (int a = 0; a < 3; ++a)
                    c[a] = int(std::floor(double(p[a]) / dx +
                                          (k >> a & 1 ? 1e-3 : -1e-3)));
                bool all = true;
                for (int n = 0; n < 8 && all; ++n)
                    all = acc.isValueOn(c + Coord(n & 1, (n >> 1) & 1, n >> 2));
                good[std::size_t(i)] = all;
            }
        }
    }
    out.vertices.resize(points.size());
    for (std::size_t i = 0; i < points.size(); ++i)
        out.vertices[i] = Eigen::Vector3f(points[i].x(), points[i].y(), points[i].z());
    out.indices.reserve(3 * tris.size() + 6 * quads.size());
    for (const auto& t : tris)
        if (good[t[0]] && good[t[1]] && good[t[2]])
            out.indices.insert(out.indices.end(), {t[0], t[1], t[2]});
    for (const auto& q : quads)
        if (good[q[0]] && good[q[1]] && good[q[2]] && good[q[3]])
            out.indices.insert(out.indices.end(), {q[0], q[1], q[2], q[0], q[2], q[3]});
    for (uint8_t g : good)
        out.dropped_points += g ? 0 : 1;
    out.mesh_s = omp_get_wtime() - t1;
    return out;
}

} // namespace peers
