// Distributed preprocessing: halo, per-stage refresh of halo copies, component merge, gathered
// scaling fit, and the all-gather of the owned model parts.
#include "preprocess_mpi.hpp"
#include "core/periodic.hpp"
#include "core/timing.hpp"
#include "fluidray/error.hpp"
#include "ghost_ids.hpp"
#include "halo.hpp"
#include "mpi_util.hpp"
#include "preprocess/hooks.hpp"
#include <algorithm>
#include <cstring>
#include <limits>
#include <memory>
#include <numeric>
#include <unordered_map>

namespace fluidray {

namespace {

using detail::displacements;
[[noreturn]] void fail(const std::string& m) {
    detail::parallel_fail(m);
}
void check(int rc, const char* what) {
    detail::check_mpi(rc, what);
}

// All-gathers a vector of trivially copyable T (per-rank lengths differ) in rank order.
template <class T> std::vector<T> allgatherv(const std::vector<T>& mine, const Communicator& comm) {
    const long long bytes = static_cast<long long>(mine.size() * sizeof(T));
    if (bytes > std::numeric_limits<int>::max()) fail("model gather larger than 2 GiB per rank");
    int n = static_cast<int>(bytes);
    std::vector<int> counts(static_cast<std::size_t>(comm.size));
    check(MPI_Allgather(&n, 1, MPI_INT, counts.data(), 1, MPI_INT, comm.comm),
          "MPI_Allgather of sizes");
    const std::vector<int> displ = displacements(counts);
    std::vector<T> all(static_cast<std::size_t>(displ.back() + counts.back()) / sizeof(T));
    check(MPI_Allgatherv(mine.data(), n, MPI_BYTE, all.data(), counts.data(), displ.data(),
                         MPI_BYTE, comm.comm),
          "MPI_Allgatherv of the model");
    return all;
}

// Union-find over dense ids; the root of a set is its smallest id.
struct UnionFind {
    std::vector<std::size_t> parent;
    explicit UnionFind(std::size_t n) : parent(n) { std::iota(parent.begin(), parent.end(), 0); }
    std::size_t find(std::size_t a) {
        while (parent[a] != a)
            a = parent[a] = parent[parent[a]];
        return a;
    }
    void unite(std::size_t a, std::size_t b) {
        a = find(a), b = find(b);
        if (a == b) return;
        if (a < b)
            parent[b] = a;
        else
            parent[a] = b;
    }
};

class MpiHooks final : public detail::PreprocessHooks {
  public:
    MpiHooks(const HaloFrame& halo, const Communicator& comm) : halo_(halo), comm_(comm) {}

    std::size_t global_components = 0;
    double exchange_s = 0.0;
    uint64_t refresh_bytes = 0; // sent by this rank

    void after_boundary(detail::Workspace& ws, std::vector<uint8_t>& thick) override {
        Stopwatch w;
        map(ws);
        struct Item {
            int32_t kind;
            uint32_t nh;
            uint32_t thick;
        };
        update<Item>(
            [&](uint32_t k, Item& it) {
                it = {ws.kind[k], ws.neighbours_h[k], thick[k]};
            },
            [&](uint32_t k, const Item& it) {
                ws.kind[k] = it.kind;
                ws.neighbours_h[k] = it.nh;
                thick[k] = static_cast<uint8_t>(it.thick);
            });
        exchange_s += w.seconds();
    }

    void after_components(detail::Workspace& ws) override {
        Stopwatch w;
        map(ws);
        // 1. The owner's local label of every halo copy.
        std::vector<int32_t> owner_label(ws.size(), -1);
        update<int32_t>([&](uint32_t k, int32_t& v) { v = k < ws.n_thick ? ws.component[k] : -1; },
                        [&](uint32_t k, const int32_t& v) { owner_label[k] = v; });
        // 2. Equivalences (my rank, my label) ~ (owner, owner's label), gathered everywhere.
        const auto key = [](int rank, int32_t label) {
            return (static_cast<uint64_t>(static_cast<uint32_t>(rank)) << 32) |
                   static_cast<uint32_t>(label);
        };
        std::vector<uint64_t> pairs;
        for (int q = 0; q < comm_.size; ++q) {
            const std::size_t b = halo_.recv_begin[static_cast<std::size_t>(q)];
            for (std::size_t s = b; s < b + halo_.recv_count[static_cast<std::size_t>(q)]; ++s) {
                const uint32_t k = to_ws_[halo_.recv_at[s]];
                if (k >= ws.n_thick) continue;
                if (owner_label[k] < 0)
                    fail("halo copy is in the thick boundary here but not on its owner");
                pairs.push_back(key(comm_.rank, ws.component[k]));
                pairs.push_back(key(q, owner_label[k]));
            }
        }
        const std::vector<uint64_t> all = allgatherv(pairs, comm_);
        // 3. Union-find over (rank, label) nodes, the same on every rank.
        std::vector<uint64_t> nodes(all);
        std::vector<uint64_t> mine;
        for (std::size_t i = 0; i < ws.n_thick; ++i)
            mine.push_back(key(comm_.rank, ws.component[i]));
        nodes.insert(nodes.end(), mine.begin(), mine.end());
        std::sort(nodes.begin(), nodes.end());
        nodes.erase(std::unique(nodes.begin(), nodes.end()), nodes.end());
        const auto id = [&](uint64_t k) {
            return static_cast<std::size_t>(std::lower_bound(nodes.begin(), nodes.end(), k) -
                                            nodes.begin());
        };
        UnionFind uf(nodes.size());
        for (std::size_t p = 0; p + 1 < all.size(); p += 2)
            uf.unite(id(all[p]), id(all[p + 1]));
        // 4. Relabel: a component's label is its smallest local member, as in the serial pipeline.
        std::unordered_map<std::size_t, int32_t> rep;
        std::vector<std::size_t> root(ws.n_thick);
        for (std::size_t i = 0; i < ws.n_thick; ++i) {
            root[i] = uf.find(id(mine[i]));
            auto it = rep.find(root[i]);
            if (it == rep.end())
                rep.emplace(root[i], static_cast<int32_t>(i));
            else
                it->second = std::min(it->second, static_cast<int32_t>(i));
        }
        std::vector<uint64_t> owned_roots;
        for (std::size_t i = 0; i < ws.n_thick; ++i) {
            ws.component[i] = rep[root[i]];
            if (!ws.ghost[i]) owned_roots.push_back(nodes[root[i]]);
        }
        // 5. Global number of components: distinct roots over all owned thick particles.
        std::sort(owned_roots.begin(), owned_roots.end());
        owned_roots.erase(std::unique(owned_roots.begin(), owned_roots.end()), owned_roots.end());
        std::vector<uint64_t> roots = allgatherv(owned_roots, comm_);
        std::sort(roots.begin(), roots.end());
        global_components =
            static_cast<std::size_t>(std::unique(roots.begin(), roots.end()) - roots.begin());
        exchange_s += w.seconds();
    }

    void after_smoothing(detail::Workspace& ws) override {
        Stopwatch w;
        update<Eigen::Vector3d>([&](uint32_t k, Eigen::Vector3d& v) { v = ws.xs[k]; },
                                [&](uint32_t k, const Eigen::Vector3d& v) { ws.xs[k] = v; });
        exchange_s += w.seconds();
    }

    detail::ScalingCurve fit_scaling(const detail::Workspace& ws, const std::vector<uint64_t>& keys,
                                     const std::vector<double>& h, const std::vector<double>& ks,
                                     const PreprocessConfig& config) override {
        Stopwatch w;
        struct Triple {
            uint64_t key;
            double h, ks;
        };
        std::vector<Triple> mine(keys.size());
        for (std::size_t i = 0; i < keys.size(); ++i)
            mine[i] = {keys[i], h[i], ks[i]};
        std::vector<Triple> all = allgatherv(mine, comm_);
        std::sort(all.begin(), all.end(), [](const Triple& a, const Triple& b) {
            return a.key != b.key ? a.key < b.key : (a.h != b.h ? a.h < b.h : a.ks < b.ks);
        });
        const std::size_t want = static_cast<std::size_t>(std::max(0, config.scaling_samples));
        if (all.size() > want) all.resize(want);
        std::vector<double> hh(all.size()), kk(all.size());
        for (std::size_t i = 0; i < all.size(); ++i)
            hh[i] = all[i].h, kk[i] = all[i].ks;
        exchange_s += w.seconds();
        return detail::fit_scaling_pairs(hh, kk, ws.h_avg, h_min_, h_max_, config);
    }

    void after_kernels(detail::Workspace& ws) override {
        Stopwatch w;
        struct Item {
            Eigen::Matrix3d G;
            uint32_t degenerate;
        };
        update<Item>(
            [&](uint32_t k, Item& it) {
                if (k < ws.n_thick)
                    it = {ws.G[k], ws.degenerate[k]};
                else
                    it = {Eigen::Matrix3d::Zero(), 0};
            },
            [&](uint32_t k, const Item& it) {
                if (k >= ws.n_thick) return;
                ws.G[k] = it.G;
                ws.degenerate[k] = static_cast<uint8_t>(it.degenerate);
            });
        exchange_s += w.seconds();
    }

    void set_h_range(double lo, double hi) { h_min_ = lo, h_max_ = hi; }

  private:
    // frame index -> workspace index, rebuilt when the workspace order changed.
    void map(const detail::Workspace& ws) {
        to_ws_.assign(ws.size(), 0);
        for (std::size_t k = 0; k < ws.size(); ++k)
            to_ws_[ws.source[k]] = static_cast<uint32_t>(k);
    }

    template <class T, class Pack, class Unpack> void update(Pack pack, Unpack unpack) {
        for (const auto& s : halo_.send)
            refresh_bytes += s.size() * sizeof(T);
        halo_update(
            halo_, sizeof(T),
            [&](std::size_t f, unsigned char* out) {
                T v{};
                pack(to_ws_[f], v);
                std::memcpy(out, static_cast<const void*>(&v), sizeof(T));
            },
            [&](std::size_t f, const unsigned char* in) {
                T v;
                std::memcpy(static_cast<void*>(&v), in, sizeof(T));
                unpack(to_ws_[f], v);
            },
            comm_);
    }

    const HaloFrame& halo_;
    const Communicator& comm_;
    std::vector<uint32_t> to_ws_;
    double h_min_ = 0.0, h_max_ = 0.0;
};

} // namespace

SurfaceModel preprocess_one_rank(const ParticleFrame& local, const PreprocessConfig& config) {
    if (!config.validated) validate(local);
    // Every ghost is another copy of an owned particle: a periodic image, left out as several
    // ranks leave them out (docs/DISTRIBUTION.md, "Periodic images").
    const FrameWithoutImages closed(local, config.attribute, true);
    PreprocessConfig cfg = config;
    cfg.validated = true;
    return preprocess(closed.frame(), cfg);
}

SurfaceModel preprocess_distributed(const ParticleFrame& local, const PreprocessConfig& config,
                                    const Communicator& comm, DistributedPreprocessStats* stats,
                                    HaloSource source) {
    if (!comm.parallel()) return preprocess_one_rank(local, config);
    DistributedPreprocessStats ds;

    // Global layout, h_avg and origin: the same numbers the single-rank pipeline derives.
    if (!config.validated) {
        ValidateOptions checks;
        checks.rank = comm.rank;
        checks.ranks = comm.size;
        all_or_none(comm, [&] { validate(local, checks); });
    }
    std::unique_ptr<FrameWithoutImages> closed;
    all_or_none(comm,
                [&] { closed = std::make_unique<FrameWithoutImages>(local, config.attribute); });
    const auto names = [&](std::size_t g) { return closed->input_ghost(g); };
    // Ghosts by global id: their owners resolved, then used as if the solver had named them.
    const GhostOwnersFromIds ids(closed->frame(), comm, names);
    const ParticleFrame& solver = ids.frame();
    GlobalFrameInfo info = global_frame_info(solver, config.attribute, comm);
    if (source == HaloSource::Own) info.ghost_owners = false;
    PreprocessConfig cfg = config;
    cfg.validated = true; // the halo frame is made of validated particles
    if (info.particles == 0) {
        ParticleFrame empty = local;
        empty.count = empty.ghost_count = 0;
        return preprocess(empty, cfg);
    }
    if (!(cfg.h_avg > 0.0)) cfg.h_avg = info.h_sum / static_cast<double>(info.particles);
    if (!cfg.fixed_origin) {
        cfg.fixed_origin = true;
        cfg.origin = 0.5 * (info.lo + info.hi);
    }

    // The rows serve the boundary pass (radius max(1, r_b) h_i) and smoothing (r_s h_i).
    const double rows_reach = cfg.use_solver_neighbours
                                  ? std::max({1.0, cfg.r_boundary, cfg.r_smooth}) * info.h_max
                                  : -1.0;
    const HaloFrame halo =
        build_halo(solver, config.attribute, info, kHaloWidth * info.h_max, rows_reach, comm, names);
    ds.halo_s = halo.exchange_s;
    ds.halo_particles = halo.halo;
    ds.solver_ghosts = halo.ghosts;
    ds.solver_rows = !halo.row_offsets.empty();
    ds.ghost_ids = ids.resolved();
    const ParticleFrame frame = halo.frame();

    // Local h range for the scaling guard, made global.
    double hr[2] = {std::numeric_limits<double>::infinity(),
                    std::numeric_limits<double>::infinity()};
    for (std::size_t i = 0; i < local.count; ++i) {
        hr[0] = std::min(hr[0], local.h(i));
        hr[1] = std::min(hr[1], -local.h(i));
    }
    double ghr[2];
    check(MPI_Allreduce(hr, ghr, 2, MPI_DOUBLE, MPI_MIN, comm.comm),
          "MPI_Allreduce of the h range");

    MpiHooks hooks(halo, comm);
    hooks.set_h_range(ghr[0], -ghr[1]);
    SurfaceModel part;
    all_or_none(comm, [&] { part = detail::preprocess_with(frame, cfg, &hooks); });
    ds.exchange_s = hooks.exchange_s;

    // Gather the owned parts.
    Stopwatch gw;
    SurfaceModel m;
    m.origin = part.origin;
    m.h_avg = part.h_avg;
    m.iso = part.iso;
    m.attribute_name = part.attribute_name;
    m.centre = allgatherv(part.centre, comm);
    m.G = allgatherv(part.G, comm);
    m.bounds = allgatherv(part.bounds, comm);
    m.coeff = allgatherv(part.coeff, comm);
    m.attribute = allgatherv(part.attribute, comm);
    m.inner_centre = allgatherv(part.inner_centre, comm);
    m.inner_radius = allgatherv(part.inner_radius, comm);
    // source_index: the index in the concatenation of all ranks' owned particles.
    {
        uint64_t offset = 0, n = local.count;
        check(MPI_Exscan(&n, &offset, 1, MPI_UINT64_T, MPI_SUM, comm.comm), "MPI_Exscan");
        if (comm.rank == 0) offset = 0;
        std::vector<uint32_t> src(part.source_index);
        for (auto& s : src)
            s = static_cast<uint32_t>(s + offset);
        m.source_index = allgatherv(src, comm);
    }
    // The gathered order is rank order; the Scene sorts kernels along a Morton curve with
    // ties broken by position, so the image does not depend on it.

    // Statistics: sums over ranks; stage times of this rank plus the distribution's.
    m.stats = part.stats;
    uint64_t c[7] = {part.stats.particles,
                     part.stats.boundary_particles,
                     part.stats.isolated_particles,
                     part.stats.degenerate_kernels,
                     halo.particle_bytes,
                     halo.index_bytes + ids.bytes(),
                     hooks.refresh_bytes};
    uint64_t s[7];
    check(MPI_Allreduce(c, s, 7, MPI_UINT64_T, MPI_SUM, comm.comm), "MPI_Allreduce of counts");
    ds.particle_bytes = s[4];
    ds.index_bytes = s[5];
    ds.refresh_bytes = s[6];
    m.stats.particles = s[0];
    m.stats.boundary_particles = s[1];
    m.stats.isolated_particles = s[2];
    m.stats.degenerate_kernels = s[3];
    m.stats.thick_particles = m.thick_count();
    m.stats.inner_particles = m.inner_count();
    m.stats.components = hooks.global_components;
    ds.gather_s = gw.seconds();
    m.stats.stage_s.insert(m.stats.stage_s.begin(), {"halo", ds.halo_s});
    m.stats.stage_s.push_back({"exchange", ds.exchange_s});
    m.stats.stage_s.push_back({"gather", ds.gather_s});
    m.stats.total_s = part.stats.total_s + ds.halo_s + ds.gather_s;
    if (stats) *stats = ds;
    return m;
}

} // namespace fluidray
