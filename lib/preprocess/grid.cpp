// Hash grid construction: points are binned concurrently into a libcuckoo map keyed by cell,
// then compacted into a lock-free open-addressing table over CSR ranges (grid.hpp).
#include "preprocess/grid.hpp"
#include "fluidray/error.hpp"
#include <algorithm>
#include <libcuckoo/cuckoohash_map.hh>
#include <limits>
#include <omp.h>
#include <sstream>

namespace fluidray::detail {

namespace {

struct CellKey {
    int64_t x, y, z;
    bool operator==(const CellKey& o) const { return x == o.x && y == o.y && z == o.z; }
};
struct CellKeyHash {
    std::size_t operator()(const CellKey& k) const {
        uint64_t h = static_cast<uint64_t>(k.x) * 0x9E3779B97F4A7C15ull;
        h ^= static_cast<uint64_t>(k.y) * 0xC2B2AE3D27D4EB4Full + (h >> 29);
        h ^= static_cast<uint64_t>(k.z) * 0x165667B19E3779F9ull + (h >> 32);
        return static_cast<std::size_t>(h ^ (h >> 31));
    }
};
// Point indices of one cell; constructed from the first run of points that lands in it.
struct CellList {
    std::vector<uint32_t> v;
    CellList(uint32_t b, uint32_t e) { append(b, e); }
    void append(uint32_t b, uint32_t e) {
        for (uint32_t t = b; t < e; ++t)
            v.push_back(t);
    }
};

bool zyx_less(const CellKey& a, const CellKey& b) {
    if (a.z != b.z) return a.z < b.z;
    if (a.y != b.y) return a.y < b.y;
    return a.x < b.x;
}

// Order inside a cell: ascending (x, y, z), ties (coincident points) by index. The visiting
// order then depends on positions only, so neighbour sums do not depend on how the particles
// are numbered (regrouping, rank decomposition).
void sort_cell(uint32_t* b, uint32_t* e, const std::vector<Eigen::Vector3d>& p) {
    std::sort(b, e, [&](uint32_t i, uint32_t j) {
        const Eigen::Vector3d &a = p[i], &c = p[j];
        if (a.x() != c.x()) return a.x() < c.x();
        if (a.y() != c.y()) return a.y() < c.y();
        if (a.z() != c.z()) return a.z() < c.z();
        return i < j;
    });
}

} // namespace

HashGrid::HashGrid(const std::vector<Eigen::Vector3d>& points, double cell) {
    build(points, points.size(), cell);
}

HashGrid::HashGrid(const std::vector<Eigen::Vector3d>& points, double cell, std::size_t count) {
    build(points, std::min(count, points.size()), cell);
}

void HashGrid::build(const std::vector<Eigen::Vector3d>& points, std::size_t n, double cell) {
    if (!(cell > 0.0) || !std::isfinite(cell)) {
        std::ostringstream s;
        s << "hash grid cell size " << cell << " is not a positive finite number";
        throw Error(Stage::Grid, s.str());
    }
    if (n >= std::numeric_limits<uint32_t>::max())
        throw Error(Stage::Grid, "hash grid holds at most 2^32-2 points");
    cell_ = cell;
    inv_cell_ = 1.0 / cell;
    if (n == 0) return;

    // Bin every point; the cell coordinates must fit comfortably in int64.
    const auto N = static_cast<int64_t>(n);
    std::vector<CellKey> key(n);
    double max_abs = 0.0;
    int bad = 0;
#pragma omp parallel for schedule(dynamic, 8192) reduction(max : max_abs) reduction(| : bad)
    for (int64_t i = 0; i < N; ++i) {
        const Eigen::Vector3d& p = points[static_cast<std::size_t>(i)];
        double c[3];
        for (int a = 0; a < 3; ++a) {
            c[a] = std::floor(p[a] * inv_cell_);
            if (!(std::abs(c[a]) < 4e18)) {
                bad |= 1;
                c[a] = 0.0;
            }
            max_abs = std::max(max_abs, std::abs(p[a]));
        }
        key[static_cast<std::size_t>(i)] = CellKey{
            static_cast<int64_t>(c[0]), static_cast<int64_t>(c[1]), static_cast<int64_t>(c[2])};
    }
    if (bad)
        throw Error(Stage::Grid, "a position is not finite or too far from the origin for the "
                                 "hash grid cell size");
    slack_ = cell_ * 1e-9 + max_abs * 1e-13;
    max_abs_ = max_abs;

    // Concurrent binning on libcuckoo: each cell collects its point indices.
    libcuckoo::cuckoohash_map<CellKey, CellList, CellKeyHash> map;
    map.reserve(n / 8 + 16);
    // Solvers usually store particles in some spatial order, so consecutive points tend to
    // share a cell: each run of equal keys costs one locked upsert instead of one per point.
    constexpr int64_t kChunk = 8192;
    const int64_t chunks = (N + kChunk - 1) / kChunk;
#pragma omp parallel for schedule(dynamic, 1)
    for (int64_t c = 0; c < chunks; ++c) {
        const int64_t i_end = std::min(N, (c + 1) * kChunk);
        for (int64_t i = c * kChunk; i < i_end;) {
            const CellKey k = key[static_cast<std::size_t>(i)];
            int64_t j = i + 1;
            while (j < i_end && key[static_cast<std::size_t>(j)] == k)
                ++j;
            const auto b = static_cast<uint32_t>(i), e = static_cast<uint32_t>(j);
            map.upsert(
                k, [b, e](CellList& l) { l.append(b, e); }, b, e);
            i = j;
        }
    }

    // Compact: cells sorted in (z, y, x) order, points sorted inside a cell, so the layout
    // does not depend on the thread interleaving above.
    std::vector<std::pair<CellKey, std::vector<uint32_t>>> cells;
    {
        auto lt = map.lock_table();
        cells.reserve(lt.size());
        for (auto& kv : lt)
            cells.emplace_back(kv.first, std::move(kv.second.v));
    }
    std::sort(cells.begin(), cells.end(),
              [](const auto& a, const auto& b) { return zyx_less(a.first, b.first); });
    const auto C = static_cast<int64_t>(cells.size());
    cell_begin_.assign(cells.size() + 1, 0);
    for (std::size_t c = 0; c < cells.size(); ++c)
        cell_begin_[c + 1] = cell_begin_[c] + static_cast<uint32_t>(cells[c].second.size());
    order_.resize(n);
    std::vector<int64_t> keys(3 * cells.size());
#pragma omp parallel for schedule(dynamic, 256)
    for (int64_t c = 0; c < C; ++c) {
        const auto& cc = cells[static_cast<std::size_t>(c)];
        uint32_t* out = order_.data() + cell_begin_[static_cast<std::size_t>(c)];
        std::copy(cc.second.begin(), cc.second.end(), out);
        sort_cell(out, out + cc.second.size(), points);
        keys[3 * c] = cc.first.x;
        keys[3 * c + 1] = cc.first.y;
        keys[3 * c + 2] = cc.first.z;
    }
    finish(points, keys, true);
}

HashGrid::HashGrid(const HashGrid& other, const std::vector<Eigen::Vector3d>& points,
                   const std::vector<uint32_t>& to_new, std::size_t keep) {
    cell_ = other.cell_;
    inv_cell_ = other.inv_cell_;
    if (to_new.size() < other.order_.size())
        throw Error(Stage::Grid, "hash grid renumbering is shorter than the grid");
    const std::size_t nc = other.cells();
    // Keep each cell's surviving points, renumbered; drop cells left empty.
    std::vector<uint32_t> kept(nc);
#pragma omp parallel for schedule(dynamic, 256)
    for (int64_t c = 0; c < static_cast<int64_t>(nc); ++c) {
        uint32_t k = 0;
        for (uint32_t s = other.cell_begin_[c]; s < other.cell_begin_[c + 1]; ++s)
            k += to_new[other.order_[s]] < keep;
        kept[static_cast<std::size_t>(c)] = k;
    }
    std::vector<uint32_t> src_cell;
    cell_begin_.assign(1, 0);
    for (std::size_t c = 0; c < nc; ++c)
        if (kept[c] > 0) {
            src_cell.push_back(static_cast<uint32_t>(c));
            cell_begin_.push_back(cell_begin_.back() + kept[c]);
        }
    const std::size_t m = src_cell.size();
    const std::size_t n = cell_begin_.back();
    order_.resize(n);
    sorted_.resize(n);
    fx_.resize(n);
    fy_.resize(n);
    fz_.resize(n);
    std::vector<int64_t> keys(3 * m);
    double max_abs = 0.0;
    // Positions do not change, so the order inside a cell stays sorted by position and the
    // point copies are taken over sequentially; only runs of coincident points need their
    // ties re-ordered by the new index.
#pragma omp parallel for schedule(dynamic, 256) reduction(max : max_abs)
    for (int64_t c = 0; c < static_cast<int64_t>(m); ++c) {
        const uint32_t oc = src_cell[static_cast<std::size_t>(c)];
        uint32_t o = cell_begin_[static_cast<std::size_t>(c)];
        const uint32_t first = o;
        for (uint32_t s = other.cell_begin_[oc]; s < other.cell_begin_[oc + 1]; ++s) {
            const uint32_t j = to_new[other.order_[s]];
            if (j >= keep) continue;
            const Eigen::Vector3d& p = other.sorted_[s];
            order_[o] = j;
            sorted_[o] = p;
            fx_[o] = other.fx_[s];
            fy_[o] = other.fy_[s];
            fz_[o] = other.fz_[s];
            ++o;
            max_abs = std::max({max_abs, std::abs(p.x()), std::abs(p.y()), std::abs(p.z())});
        }
        for (uint32_t a = first; a < o;) {
            uint32_t b = a + 1;
            while (b < o && sorted_[b] == sorted_[a])
                ++b;
            if (b - a > 1) std::sort(order_.begin() + a, order_.begin() + b);
            a = b;
        }
        for (int a = 0; a < 3; ++a)
            keys[3 * c + a] = other.cell_key_[3 * oc + a];
    }
    (void)points;
    slack_ = cell_ * 1e-9 + max_abs * 1e-13;
    max_abs_ = max_abs;
    finish(points, keys, false);
}

void HashGrid::finish(const std::vector<Eigen::Vector3d>& points, const std::vector<int64_t>& keys,
                      bool gather) {
    const std::size_t n = order_.size(), nc = cell_begin_.size() - 1;
    cell_key_ = keys;
    if (gather) {
        sorted_.resize(n);
        fx_.resize(n);
        fy_.resize(n);
        fz_.resize(n);
#pragma omp parallel for schedule(dynamic, 8192)
        for (int64_t k = 0; k < static_cast<int64_t>(n); ++k) {
            const Eigen::Vector3d& p = points[order_[static_cast<std::size_t>(k)]];
            sorted_[k] = p;
            fx_[k] = static_cast<float>(p.x());
            fy_[k] = static_cast<float>(p.y());
            fz_[k] = static_cast<float>(p.z());
        }
    }
    lo_[0] = lo_[1] = lo_[2] = std::numeric_limits<int64_t>::max();
    hi_[0] = hi_[1] = hi_[2] = std::numeric_limits<int64_t>::min();
    for (std::size_t c = 0; c < nc; ++c)
        for (int a = 0; a < 3; ++a) {
            lo_[a] = std::min(lo_[a], keys[3 * c + a]);
            hi_[a] = std::max(hi_[a], keys[3 * c + a]);
        }
    if (nc == 0) {
        lo_[0] = lo_[1] = lo_[2] = 0;
        hi_[0] = hi_[1] = hi_[2] = -1;
    }
    build_rows();
    table_.clear();
    if (!row_start_.empty()) return;
    // Open addressing with linear probing at load <= 1/2.
    std::size_t cap = 16;
    while (cap < 2 * nc)
        cap *= 2;
    table_.assign(cap, Slot{0, 0, 0, 0, 0});
    mask_ = cap - 1;
    for (std::size_t c = 0; c < nc; ++c) {
        const int64_t* k = &keys[3 * c];
        uint64_t s = hash(k[0], k[1], k[2]) & mask_;
        while (table_[s].end != 0)
            s = (s + 1) & mask_;
        table_[s] = Slot{k[0], k[1], k[2], cell_begin_[c], cell_begin_[c + 1]};
    }
}

void HashGrid::build_rows() {
    row_start_.clear();
    const std::size_t nc = cells();
    if (nc == 0) return;
    double entries = 1.0;
    for (int a = 0; a < 3; ++a) {
        row_dim_[a] = hi_[a] - lo_[a] + 1;
        entries *= static_cast<double>(row_dim_[a] + (a == 0));
    }
    // At most 8 entries (32 bytes) per point, the size of the points' own copies.
    if (entries > 8.0 * static_cast<double>(order_.size()) + 4096.0) return;
    const auto rows = static_cast<std::size_t>(row_dim_[1] * row_dim_[2]);
    const auto stride = static_cast<std::size_t>(row_dim_[0] + 1);
    // Each row's cells [first[r], first[r + 1]) in CSR order, which is (z, y, x).
    std::vector<uint32_t> first(rows + 1, 0);
    for (std::size_t c = 0; c < nc; ++c) {
        const int64_t* k = &cell_key_[3 * c];
        ++first[static_cast<std::size_t>((k[2] - lo_[2]) * row_dim_[1] + (k[1] - lo_[1])) + 1];
    }
    for (std::size_t r = 0; r < rows; ++r)
        first[r + 1] += first[r];
    row_start_.assign(rows * stride, 0);
#pragma omp parallel for schedule(dynamic, 256)
    for (int64_t rr = 0; rr < static_cast<int64_t>(rows); ++rr) {
        const auto r = static_cast<std::size_t>(rr);
        uint32_t c = first[r];
        const uint32_t ce = first[r + 1];
        if (c == ce) continue; // empty row: every range is empty
        uint32_t* s = row_start_.data() + r * stride;
        for (std::size_t a = 0; a < stride; ++a) {
            while (c < ce && cell_key_[3 * c] < lo_[0] + static_cast<int64_t>(a))
                ++c;
            s[a] = cell_begin_[c];
        }
    }
}

std::vector<uint32_t> HashGrid::within(const Eigen::Vector3d& q, double r) const {
    std::vector<uint32_t> out;
    for_each_within(q, r, [&](uint32_t j, double) { out.push_back(j); });
    std::sort(out.begin(), out.end());
    return out;
}

} // namespace fluidray::detail
