// Halo construction (the solver's ghosts by an index exchange, the missing copies by owned
// bounds and cells) and the owner-to-copy refresh (MPI_Alltoallv).
#include "halo.hpp"
#include "core/timing.hpp"
#include "fluidray/error.hpp"
#include "mpi_util.hpp"
#include <algorithm>
#include <cmath>
#include <cstring>
#include <limits>
#include <sstream>
#include <unordered_set>

namespace fluidray {

namespace {

using detail::check_mpi;
using detail::displacements;
using detail::exchange;
[[noreturn]] void fail(const std::string& m) {
    detail::parallel_fail(m);
}
void check(int rc, const char* what) {
    check_mpi(rc, what);
}

// Distance from p to the box [lo, hi]; +inf for an empty box.
double box_distance(const Eigen::Vector3d& p, const Eigen::Vector3d& lo,
                    const Eigen::Vector3d& hi) {
    if (!(lo.x() <= hi.x())) return std::numeric_limits<double>::infinity();
    const Eigen::Vector3d d = (lo - p).cwiseMax(p - hi).cwiseMax(0.0);
    return d.norm();
}

// A cell of a regular grid of cell size `size`, by integer coordinates.
struct Cell {
    int64_t x, y, z;
    bool operator==(const Cell& o) const { return x == o.x && y == o.y && z == o.z; }
    bool operator<(const Cell& o) const {
        return x != o.x ? x < o.x : (y != o.y ? y < o.y : z < o.z);
    }
};
struct CellHash {
    std::size_t operator()(const Cell& c) const {
        uint64_t h = static_cast<uint64_t>(c.x) * 0x9E3779B97F4A7C15ull;
        h ^= static_cast<uint64_t>(c.y) * 0xC2B2AE3D27D4EB4Full + (h >> 29);
        h ^= static_cast<uint64_t>(c.z) * 0x165667B19E3779F9ull + (h >> 32);
        return static_cast<std::size_t>(h ^ (h >> 31));
    }
};
Cell cell_of(const Eigen::Vector3d& p, double size) {
    return {static_cast<int64_t>(std::floor(p.x() / size)),
            static_cast<int64_t>(std::floor(p.y() / size)),
            static_cast<int64_t>(std::floor(p.z() / size))};
}

// Where a rank's owned particles are, finer than their bounds (a rank whose domain is a run of
// a space-filling curve has bounds that reach far beyond its particles): the cells of size
// width / 2 they occupy. A particle within `width` of an owned one lies in a cell within
// `width` of an occupied cell (box to box, two cells), so near() holds for it; farther ones
// pass by at most a cell diagonal. Without cells (coordinates too large for them) near() is the
// bounds test alone.
class Domain {
  public:
    Domain(const Eigen::Vector3d& lo, const Eigen::Vector3d& hi, double width,
           const std::vector<Cell>& cells)
        : lo_(lo), hi_(hi), width_(width), cell_(0.5 * width) {
        for (const Cell& c : cells)
            for (int a = -3; a <= 3; ++a)
                for (int b = -3; b <= 3; ++b)
                    for (int d = -3; d <= 3; ++d)
                        if (gap(a) + gap(b) + gap(d) <= 4)
                            near_.insert({c.x + a, c.y + b, c.z + d});
        cells_ = !cells.empty();
    }
    bool near(const Eigen::Vector3d& p) const {
        return box_distance(p, lo_, hi_) <= width_ && (!cells_ || near_.count(cell_of(p, cell_)));
    }

  private:
    static int gap(int k) { // squared gap between cells k apart, in cells
        const int g = std::max(std::abs(k) - 1, 0);
        return g * g;
    }
    Eigen::Vector3d lo_, hi_;
    double width_, cell_;
    bool cells_ = false;
    std::unordered_set<Cell, CellHash> near_;
};

// The cells of size width / 2 this rank's owned particles occupy, sorted; none when the frame's
// coordinates in cells would not fit 2^40 (then the bounds alone describe a domain).
std::vector<Cell> occupied_cells(const ParticleFrame& f, const GlobalFrameInfo& info,
                                 double width) {
    std::vector<Cell> cells;
    const double cell = 0.5 * width;
    const double reach = info.lo.cwiseAbs().cwiseMax(info.hi.cwiseAbs()).maxCoeff() / cell;
    if (!(cell > 0.0) || !(reach < 1e12)) return cells;
    for (std::size_t i = 0; i < f.count; ++i)
        cells.push_back(cell_of(f.position.vec3(i), cell));
    std::sort(cells.begin(), cells.end());
    cells.erase(std::unique(cells.begin(), cells.end()), cells.end());
    return cells;
}

enum Field {
    Count,
    HasV,
    HasH,
    HasKind,
    HasAttr,
    AttrComps,
    ConstH,
    HSum,
    HMax,
    Lo,
    Hi = Lo + 3,
    GhostOwners = Hi + 3, // 1 when the rank's ghosts (if any) name their owners
    HasGhosts,
    GhostWidth,
    Fields
};

} // namespace

GlobalFrameInfo global_frame_info(const ParticleFrame& local, const std::string& attribute,
                                  const Communicator& comm) {
    const std::size_t n = local.count;
    const NamedArray* attr = attribute.empty() ? nullptr : local.find_attribute(attribute);
    double mine[Fields];
    mine[Count] = static_cast<double>(n);
    mine[HasV] = !local.velocity.empty();
    mine[HasH] = !local.smoothing_length.empty();
    mine[HasKind] = !local.kind.empty();
    mine[HasAttr] = attr != nullptr;
    mine[AttrComps] = attr ? attr->view.components : 1;
    mine[ConstH] = local.constant_h;
    double hs = 0.0, hm = 0.0;
    Eigen::Vector3d lo = Eigen::Vector3d::Constant(std::numeric_limits<double>::infinity()),
                    hi = -lo;
    for (std::size_t i = 0; i < n; ++i) {
        const double h = local.h(i);
        hs += h;
        hm = std::max(hm, h);
        const Eigen::Vector3d p = local.position.vec3(i);
        lo = lo.cwiseMin(p);
        hi = hi.cwiseMax(p);
    }
    mine[HSum] = hs;
    mine[HMax] = hm;
    for (int c = 0; c < 3; ++c)
        mine[Lo + c] = lo[c], mine[Hi + c] = hi[c];
    mine[GhostOwners] = local.ghost_count == 0 || !local.ghost_owner.empty();
    mine[HasGhosts] = local.ghost_count > 0;
    mine[GhostWidth] = local.ghost_width;

    const int size = comm.mpi ? comm.size : 1;
    std::vector<double> table(static_cast<std::size_t>(size) * Fields);
    if (comm.mpi)
        check(MPI_Allgather(mine, Fields, MPI_DOUBLE, table.data(), Fields, MPI_DOUBLE, comm.comm),
              "MPI_Allgather of the frame layout");
    else
        std::copy(mine, mine + Fields, table.begin());

    GlobalFrameInfo g;
    g.lo = Eigen::Vector3d::Constant(std::numeric_limits<double>::infinity());
    g.hi = -g.lo;
    int reference = -1;
    const char* names[] = {"", "velocity", "smoothing_length", "kind", "attribute"};
    g.rank_counts.assign(static_cast<std::size_t>(size), 0);
    bool owners = true, ghosts = false;
    g.ghost_width.assign(static_cast<std::size_t>(size), 0.0);
    for (int r = 0; r < size; ++r) {
        const double* t = &table[static_cast<std::size_t>(r) * Fields];
        g.rank_counts[static_cast<std::size_t>(r)] = static_cast<std::size_t>(t[Count]);
        owners = owners && t[GhostOwners] != 0;
        ghosts = ghosts || t[HasGhosts] != 0;
        g.ghost_width[static_cast<std::size_t>(r)] = t[GhostWidth];
        if (t[Count] == 0) continue;
        g.particles += static_cast<std::size_t>(t[Count]);
        g.h_sum += t[HSum];
        g.h_max = std::max(g.h_max, t[HMax]);
        for (int c = 0; c < 3; ++c) {
            g.lo[c] = std::min(g.lo[c], t[Lo + c]);
            g.hi[c] = std::max(g.hi[c], t[Hi + c]);
        }
        if (reference < 0) {
            reference = r;
            continue;
        }
        const double* ref = &table[static_cast<std::size_t>(reference) * Fields];
        for (int k = HasV; k <= HasAttr; ++k)
            if (t[k] != ref[k])
                fail("ranks " + std::to_string(reference) + " and " + std::to_string(r) +
                     " disagree on passing '" + (k == HasAttr ? attribute : std::string(names[k])) +
                     "'");
        if (t[AttrComps] != ref[AttrComps])
            fail("ranks " + std::to_string(reference) + " and " + std::to_string(r) +
                 " pass attribute '" + attribute + "' with different component counts");
        if (ref[HasH] == 0 && t[ConstH] != ref[ConstH])
            fail("ranks " + std::to_string(reference) + " and " + std::to_string(r) +
                 " pass different constant_h without a smoothing_length array");
    }
    if (reference >= 0) {
        const double* ref = &table[static_cast<std::size_t>(reference) * Fields];
        g.has_velocity = ref[HasV] != 0;
        g.has_h = ref[HasH] != 0;
        g.has_kind = ref[HasKind] != 0;
        g.has_attribute = ref[HasAttr] != 0;
        g.attribute_components = static_cast<int>(ref[AttrComps]);
        g.constant_h = ref[ConstH];
    }
    g.ghost_owners = owners && ghosts;
    return g;
}

namespace {

// Every particle as a record of doubles (exact for float, double and int32 kinds), in the order
// of the HaloFrame arrays.
class Records {
  public:
    Records(const ParticleFrame& f, const std::string& attribute, const GlobalFrameInfo& info)
        : f_(f), info_(info), attr_(attribute.empty() ? nullptr : f.find_attribute(attribute)),
          comps_(info.attribute_components),
          size_(3 + (info.has_velocity ? 3 : 0) + (info.has_h ? 1 : 0) + (info.has_kind ? 1 : 0) +
                (info.has_attribute ? comps_ : 0)) {}
    int size() const { return size_; }
    void pack(std::size_t i, double* o) const {
        for (int c = 0; c < 3; ++c)
            *o++ = f_.position.get(i, c);
        if (info_.has_velocity)
            for (int c = 0; c < 3; ++c)
                *o++ = f_.velocity.get(i, c);
        if (info_.has_h) *o++ = f_.smoothing_length.get(i);
        if (info_.has_kind) *o++ = static_cast<double>(f_.kind.get_int(i));
        if (info_.has_attribute)
            for (int c = 0; c < comps_; ++c)
                *o++ = attr_ ? attr_->view.get(i, c) : 0.0;
    }
    // Into the arrays of hf (sized for `total` particles).
    void unpack(const double* r, std::size_t i, HaloFrame& hf) const {
        for (int c = 0; c < 3; ++c)
            hf.position[i * 3 + c] = *r++;
        if (info_.has_velocity)
            for (int c = 0; c < 3; ++c)
                hf.velocity[i * 3 + c] = *r++;
        if (info_.has_h) hf.smoothing_length[i] = *r++;
        if (info_.has_kind) hf.kind[i] = static_cast<int32_t>(*r++);
        if (info_.has_attribute)
            for (int c = 0; c < comps_; ++c)
                hf.attribute[i * comps_ + c] = *r++;
    }
    void allocate(HaloFrame& hf, std::size_t total, const std::string& attribute) const {
        hf.position.resize(total * 3);
        if (info_.has_velocity) hf.velocity.resize(total * 3);
        if (info_.has_h) hf.smoothing_length.resize(total);
        if (info_.has_kind) hf.kind.resize(total);
        hf.constant_h = info_.constant_h;
        if (info_.has_attribute) {
            hf.attribute_name = attr_ ? attr_->name : attribute;
            hf.attribute_components = comps_;
            hf.attribute.resize(total * static_cast<std::size_t>(comps_));
        }
    }

  private:
    const ParticleFrame& f_;
    const GlobalFrameInfo& info_;
    const NamedArray* attr_;
    int comps_, size_;
};

// A ghost: the owner's index of its particle and its index among the frame's ghosts.
struct Held {
    uint32_t owner_index;
    uint32_t ghost;
    bool operator<(const Held& o) const {
        return owner_index != o.owner_index ? owner_index < o.owner_index : ghost < o.ghost;
    }
};

// The frame's ghosts by owner, each list ascending by owner index. Throws Error(Stage::Input)
// naming the ghost whose owner index is not one of the owner's particles or that repeats one.
std::vector<std::vector<Held>>
ghosts_by_owner(const ParticleFrame& f, const GlobalFrameInfo& info, int rank,
                const std::function<std::size_t(std::size_t)>& name) {
    const int size = static_cast<int>(info.rank_counts.size());
    auto which = [&](std::size_t g) {
        const std::size_t at = name ? name(g) : f.count + g;
        return "ghost " + std::to_string(at - f.count) + " (frame index " + std::to_string(at) +
               ")";
    };
    std::vector<std::vector<Held>> held(static_cast<std::size_t>(size));
    for (std::size_t g = 0; g < f.ghost_count; ++g) {
        const int64_t q = f.ghost_owner.get_int(g), k = f.ghost_owner_index.get_int(g);
        // validate() has checked the rank (ValidateOptions::rank/ranks); the index only the
        // owner's count can check.
        if (q < 0 || q >= size || q == rank)
            throw Error(Stage::Input, "ghost_owner is rank " + std::to_string(q) + " at " +
                                          which(g) + ", not another rank of the " +
                                          std::to_string(size));
        const std::size_t owned = info.rank_counts[static_cast<std::size_t>(q)];
        if (k < 0 || static_cast<uint64_t>(k) >= owned)
            throw Error(Stage::Input, "ghost_owner_index is " + std::to_string(k) + " at " +
                                          which(g) + ", but its owner, rank " + std::to_string(q) +
                                          ", owns " + std::to_string(owned) +
                                          " particles (indices 0.." +
                                          std::to_string(static_cast<long long>(owned) - 1) + ")");
        held[static_cast<std::size_t>(q)].push_back(
            {static_cast<uint32_t>(k), static_cast<uint32_t>(g)});
    }
    for (int q = 0; q < size; ++q) {
        auto& h = held[static_cast<std::size_t>(q)];
        std::sort(h.begin(), h.end());
        for (std::size_t k = 1; k < h.size(); ++k)
            if (h[k].owner_index == h[k - 1].owner_index)
                throw Error(Stage::Input, which(h[k - 1].ghost) + " and " + which(h[k].ghost) +
                                              " are both particle " +
                                              std::to_string(h[k].owner_index) + " of rank " +
                                              std::to_string(q) +
                                              " (ghost_owner, ghost_owner_index): a particle "
                                              "would count twice");
    }
    return held;
}

// The values of a copy that the stages read before the owner's refreshes overwrite them:
// position, h and (solver kinds) kind, which marks the thick boundary around it.
constexpr int kChecked = 5;
void checked_values(const ParticleFrame& f, std::size_t i, double* v) {
    for (int c = 0; c < 3; ++c)
        v[c] = f.position.get(i, c);
    v[3] = f.h(i);
    v[4] = f.kind.empty() ? 0.0 : static_cast<double>(f.kind.get_int(i));
}

uint64_t mix(uint64_t h, double v) {
    uint64_t z;
    std::memcpy(&z, &v, sizeof z);
    z = h ^ (z + 0x9e3779b97f4a7c15ULL + (h << 6) + (h >> 2));
    z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ULL;
    z = (z ^ (z >> 27)) * 0x94d049bb133111ebULL;
    return z ^ (z >> 31);
}

// Ghosts must hold their owners' current values (a stale ghost, an image not marked periodic
// or a wrong owner index would silently change the surface): checked_values. One hash per pair of
// ranks compares them all; on a mismatch the owners send the values and the holder names the first
// ghost that differs. Collective; throws Error(Stage::Input) on every rank alike.
void check_ghost_values(const ParticleFrame& f, const std::vector<std::vector<Held>>& held,
                        const std::vector<std::vector<uint32_t>>& holds, const Communicator& comm,
                        const std::function<std::size_t(std::size_t)>& name, uint64_t& bytes) {
    const int size = comm.size;
    double v[kChecked];
    std::vector<uint64_t> mine(static_cast<std::size_t>(size), 0), theirs(mine.size(), 0);
    for (int q = 0; q < size; ++q)
        for (const Held& h : held[static_cast<std::size_t>(q)]) {
            checked_values(f, f.count + h.ghost, v);
            for (double x : v)
                mine[static_cast<std::size_t>(q)] = mix(mine[static_cast<std::size_t>(q)], x);
        }
    check(MPI_Alltoall(mine.data(), 1, MPI_UINT64_T, theirs.data(), 1, MPI_UINT64_T, comm.comm),
          "MPI_Alltoall of ghost checks");
    bytes += sizeof(uint64_t) * static_cast<uint64_t>(size - 1);
    int bad = 0;
    for (int q = 0; q < size; ++q) {
        uint64_t h = 0;
        for (uint32_t i : holds[static_cast<std::size_t>(q)]) {
            checked_values(f, i, v);
            for (double x : v)
                h = mix(h, x);
        }
        bad = bad || h != theirs[static_cast<std::size_t>(q)];
    }
    int any = 0;
    check(MPI_Allreduce(&bad, &any, 1, MPI_INT, MPI_MAX, comm.comm),
          "MPI_Allreduce of ghost checks");
    if (!any) return;
    // A frame about to fail: the owners' values, to say which ghost differs.
    std::vector<std::vector<double>> out(static_cast<std::size_t>(size));
    for (int q = 0; q < size; ++q)
        for (uint32_t i : holds[static_cast<std::size_t>(q)]) {
            checked_values(f, i, v);
            out[static_cast<std::size_t>(q)].insert(out[static_cast<std::size_t>(q)].end(), v,
                                                    v + kChecked);
        }
    const auto owners = exchange(out, comm, "MPI_Alltoallv of ghost values");
    all_or_none(comm, [&] {
        static const char* const names[kChecked] = {"x", "y", "z", "h", "kind"};
        for (int q = 0; q < size; ++q) {
            const auto& hs = held[static_cast<std::size_t>(q)];
            for (std::size_t k = 0; k < hs.size(); ++k) {
                checked_values(f, f.count + hs[k].ghost, v);
                for (int c = 0; c < kChecked; ++c) {
                    const double o = owners[static_cast<std::size_t>(q)][k * kChecked + c];
                    if (std::memcmp(&o, &v[c], sizeof o) == 0) continue;
                    const std::size_t at = name ? name(hs[k].ghost) : f.count + hs[k].ghost;
                    std::ostringstream s;
                    s.precision(17);
                    s << "ghost " << at - f.count << " (frame index " << at << ") has " << names[c]
                      << " = " << v[c] << ", but its owner, rank " << q << ", has " << o
                      << " for particle " << hs[k].owner_index
                      << ": ghosts must hold their owners' current values (refresh them before "
                         "the frame; a periodic image must be marked in ghost_periodic)";
                    throw Error(Stage::Input, s.str());
                }
            }
        }
    });
    fail("ghost values differ from their owners' but no ghost was found that differs");
}

} // namespace

ParticleFrame HaloFrame::frame() const {
    ParticleFrame f = GatheredFrame::frame();
    f.ghost_count = halo;
    if (!row_offsets.empty()) {
        f.neighbour_offsets = row_offsets;
        f.neighbour_indices = row_indices;
        f.neighbour_half = row_half;
        f.neighbour_self = row_self;
        f.neighbour_radius_h = row_radius_h;
    }
    return f;
}

HaloFrame build_halo(const ParticleFrame& local, const std::string& attribute,
                     const GlobalFrameInfo& info, double width, double rows_reach,
                     const Communicator& comm,
                     const std::function<std::size_t(std::size_t)>& names) {
    Stopwatch watch;
    const std::size_t n = local.count;
    const int size = comm.mpi ? comm.size : 1, rank = comm.mpi ? comm.rank : 0;
    const auto us = static_cast<std::size_t>(size);
    const Records records(local, attribute, info);
    const int rec = records.size();
    const bool use_ghosts = info.ghost_owners && comm.parallel();
    HaloFrame hf;
    hf.count = n;

    // 1. Where every rank's owned particles are: bounds, and the cells of ranks that need
    // copies sent.
    Eigen::Vector3d lo = Eigen::Vector3d::Constant(std::numeric_limits<double>::infinity()),
                    hi = -lo;
    for (std::size_t i = 0; i < n; ++i) {
        const Eigen::Vector3d p = local.position.vec3(i);
        lo = lo.cwiseMin(p);
        hi = hi.cwiseMax(p);
    }
    double box[6] = {lo.x(), lo.y(), lo.z(), hi.x(), hi.y(), hi.z()};
    std::vector<double> boxes(us * 6);
    if (comm.mpi)
        check(MPI_Allgather(box, 6, MPI_DOUBLE, boxes.data(), 6, MPI_DOUBLE, comm.comm),
              "MPI_Allgather of owned bounds");
    else
        std::copy(box, box + 6, boxes.begin());
    auto needs_copies = [&](int q) {
        return q != rank && !(use_ghosts && info.ghost_width[static_cast<std::size_t>(q)] >= width);
    };
    std::vector<std::vector<Cell>> cells(us);
    {
        std::vector<std::vector<Cell>> out(us);
        const std::vector<Cell> mine = !use_ghosts || local.ghost_width < width
                                           ? occupied_cells(local, info, width)
                                           : std::vector<Cell>{};
        for (int q = 0; q < size; ++q)
            if (q != rank) out[static_cast<std::size_t>(q)] = mine;
        cells = exchange(out, comm, "MPI_Alltoallv of occupied cells");
        hf.index_bytes += mine.size() * sizeof(Cell) * static_cast<uint64_t>(size - 1);
    }

    // 2. The solver's ghosts by owner; each owner learns which of its particles a rank holds
    // (hf.send starts with them, in the order of that rank's copies).
    std::vector<std::vector<Held>> held(us);
    hf.send.assign(us, {});
    if (use_ghosts) {
        all_or_none(comm, [&] { held = ghosts_by_owner(local, info, rank, names); });
        std::vector<std::vector<uint32_t>> idx(us);
        for (int q = 0; q < size; ++q) {
            for (const Held& h : held[static_cast<std::size_t>(q)])
                idx[static_cast<std::size_t>(q)].push_back(h.owner_index);
            hf.index_bytes += idx[static_cast<std::size_t>(q)].size() * sizeof(uint32_t);
            hf.ghosts += held[static_cast<std::size_t>(q)].size();
        }
        hf.send = exchange(idx, comm, "MPI_Alltoallv of ghost indices");
        check_ghost_values(local, held, hf.send, comm, names, hf.index_bytes);
    }

    // 3. What the ghosts miss: owned particles within `width` of each rank's owned bounds that
    // the rank does not hold (all of them without ghosts, none for a wide enough layer).
    std::vector<std::vector<uint32_t>> shell(us);
    std::vector<std::vector<double>> out(us);
    for (int q = 0; q < size; ++q) {
        if (!needs_copies(q)) continue;
        const double* b = &boxes[static_cast<std::size_t>(q) * 6];
        const Domain domain({b[0], b[1], b[2]}, {b[3], b[4], b[5]}, width,
                            cells[static_cast<std::size_t>(q)]);
        const auto& holds = hf.send[static_cast<std::size_t>(q)]; // ascending
        auto next = holds.begin();
        for (std::size_t i = 0; i < n; ++i) {
            while (next != holds.end() && *next < i)
                ++next;
            if (next != holds.end() && *next == i) continue;
            if (!domain.near(local.position.vec3(i))) continue;
            shell[static_cast<std::size_t>(q)].push_back(static_cast<uint32_t>(i));
        }
        auto& o = out[static_cast<std::size_t>(q)];
        o.resize(shell[static_cast<std::size_t>(q)].size() * static_cast<std::size_t>(rec));
        for (std::size_t k = 0; k < shell[static_cast<std::size_t>(q)].size(); ++k)
            records.pack(shell[static_cast<std::size_t>(q)][k], &o[k * rec]);
        hf.particle_bytes += o.size() * sizeof(double);
    }
    const std::vector<std::vector<double>> got =
        exchange(out, comm, "MPI_Alltoallv of halo particles");
    for (int q = 0; q < size; ++q) {
        auto& s = hf.send[static_cast<std::size_t>(q)];
        s.insert(s.end(), shell[static_cast<std::size_t>(q)].begin(),
                 shell[static_cast<std::size_t>(q)].end());
    }

    // 4. The frame: owned, the solver's ghosts at their indices, then the copies sent; the
    // slots of rank q: its particles we hold as ghosts (the order of send[q] on q), then those
    // it sent.
    const std::size_t held_total = use_ghosts ? local.ghost_count : 0;
    std::size_t sent_total = 0;
    for (int q = 0; q < size; ++q)
        sent_total += got[static_cast<std::size_t>(q)].size() / static_cast<std::size_t>(rec);
    hf.halo = held_total + sent_total;
    const std::size_t total = n + hf.halo;
    records.allocate(hf, total, attribute);
    std::vector<double> r(static_cast<std::size_t>(rec));
    for (std::size_t i = 0; i < n + held_total; ++i) {
        records.pack(i, r.data());
        records.unpack(r.data(), i, hf);
    }
    hf.recv_begin.assign(us, 0);
    hf.recv_count.assign(us, 0);
    hf.recv_at.reserve(hf.halo);
    std::size_t at = n + held_total; // the next sent copy
    for (int q = 0; q < size; ++q) {
        hf.recv_begin[static_cast<std::size_t>(q)] = hf.recv_at.size();
        for (const Held& h : held[static_cast<std::size_t>(q)])
            hf.recv_at.push_back(static_cast<uint32_t>(n + h.ghost));
        const auto& g = got[static_cast<std::size_t>(q)];
        for (std::size_t k = 0; k < g.size(); k += static_cast<std::size_t>(rec)) {
            records.unpack(&g[k], at, hf);
            hf.recv_at.push_back(static_cast<uint32_t>(at++));
        }
        hf.recv_count[static_cast<std::size_t>(q)] =
            hf.recv_at.size() - hf.recv_begin[static_cast<std::size_t>(q)];
    }

    // 5. The solver's rows of the owned particles, in place, when nothing sent is near them.
    const bool rows = rows_reach >= 0.0 && use_ghosts && !local.neighbour_offsets.empty() &&
                      !local.neighbour_indices.empty() &&
                      info.ghost_width[static_cast<std::size_t>(rank)] >= rows_reach;
    if (rows) {
        if (total > static_cast<std::size_t>(std::numeric_limits<int32_t>::max()))
            fail("neighbour rows are used for at most 2^31 - 1 particles per rank");
        hf.row_offsets = local.neighbour_offsets;
        hf.row_indices = local.neighbour_indices;
        hf.row_half = local.neighbour_half;
        hf.row_self = local.neighbour_self;
        hf.row_radius_h = local.neighbour_radius_h;
    }
    hf.exchange_s = watch.seconds();
    return hf;
}

void halo_update(const HaloFrame& hf, std::size_t bytes,
                 const std::function<void(std::size_t, unsigned char*)>& pack,
                 const std::function<void(std::size_t, const unsigned char*)>& unpack,
                 const Communicator& comm) {
    if (!comm.parallel() || bytes == 0) return;
    const int size = comm.size;
    std::vector<int> sc(static_cast<std::size_t>(size)), rc(static_cast<std::size_t>(size));
    std::size_t nsend = 0;
    for (int q = 0; q < size; ++q) {
        sc[static_cast<std::size_t>(q)] =
            detail::exchange_count(hf.send[static_cast<std::size_t>(q)].size() * bytes, "halo update");
        rc[static_cast<std::size_t>(q)] =
            detail::exchange_count(hf.recv_count[static_cast<std::size_t>(q)] * bytes, "halo update");
        nsend += hf.send[static_cast<std::size_t>(q)].size();
    }
    std::vector<unsigned char> out(nsend * bytes), in(hf.halo * bytes);
    std::size_t k = 0;
    for (int q = 0; q < size; ++q)
        for (uint32_t f : hf.send[static_cast<std::size_t>(q)])
            pack(f, &out[(k++) * bytes]);
    const std::vector<int> sd = displacements(sc), rd = displacements(rc);
    check(MPI_Alltoallv(out.data(), sc.data(), sd.data(), MPI_BYTE, in.data(), rc.data(), rd.data(),
                        MPI_BYTE, comm.comm),
          "MPI_Alltoallv of halo values");
    for (std::size_t h = 0; h < hf.halo; ++h)
        unpack(hf.recv_at[h], &in[h * bytes]);
}

} // namespace fluidray
