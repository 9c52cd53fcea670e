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
bool zyx_less(const CellKey& a, const CellKey& b) {
    if (a.z != b.z) return a.z < b.z;
    if (a.y != b.y) return a.y < b.y;
    return a.x < b.x;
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
    bool bad = false;
#pragma omp parallel for schedule(static) reduction(max : max_abs) reduction(|| : bad)
    for (int64_t i = 0; i < N; ++i) {
        const Eigen::Vector3d& p = points[static_cast<std::size_t>(i)];
        double c[3];
        for (int a = 0; a < 3; ++a) {
            c[a] = std::floor(p[a] * inv_cell_);
            if (!(std::abs(c[a]) < 4e18)) bad = true;
            max_abs = std::max(max_abs, std::abs(p[a]));
        }
        key[static_cast<std::size_t>(i)] = bad ? CellKey{0, 0, 0}
                                               : CellKey{static_cast<int64_t>(c[0]),
                                                         static_cast<int64_t>(c[1]),
                                                         static_cast<int64_t>(c[2])};
    }
    if (bad)
        throw Error(Stage::Grid, "a position is not finite or too far from the origin for the "
                                 "hash grid cell size");
    slack_ = cell_ * 1e-9 + max_abs * 1e-13;

    // Concurrent binning on libcuckoo: each cell collects its point indices.
    libcuckoo::cuckoohash_map<CellKey, std::vector<uint32_t>, CellKeyHash> map;
    map.reserve(n / 8 + 16);
#pragma omp parallel for schedule(dynamic, 4096)
    for (int64_t i = 0; i < N; ++i) {
        const auto idx = static_cast<uint32_t>(i);
        map.upsert(
            key[static_cast<std::size_t>(i)], [idx](std::vector<uint32_t>& v) { v.push_back(idx); },
            std::size_t(1), idx);
    }

    // Compact: cells sorted in (z, y, x) order, indices ascending inside a cell, so the layout
    // does not depend on the thread interleaving above.
    std::vector<std::pair<CellKey, std::vector<uint32_t>>> cells;
    {
        auto lt = map.lock_table();
        cells.reserve(lt.size());
        for (auto& kv : lt) cells.emplace_back(kv.first, std::move(kv.second));
    }
    std::sort(cells.begin(), cells.end(),
              [](const auto& a, const auto& b) { return zyx_less(a.first, b.first); });
    const auto C = static_cast<int64_t>(cells.size());
#pragma omp parallel for schedule(dynamic, 64)
    for (int64_t c = 0; c < C; ++c) {
        auto& v = cells[static_cast<std::size_t>(c)].second;
        std::sort(v.begin(), v.end());
    }
    cell_begin_.assign(cells.size() + 1, 0);
    for (std::size_t c = 0; c < cells.size(); ++c)
        cell_begin_[c + 1] = cell_begin_[c] + static_cast<uint32_t>(cells[c].second.size());
    order_.resize(n);
    sorted_.resize(n);
    lo_[0] = lo_[1] = lo_[2] = std::numeric_limits<int64_t>::max();
    hi_[0] = hi_[1] = hi_[2] = std::numeric_limits<int64_t>::min();
    for (const auto& c : cells) {
        lo_[0] = std::min(lo_[0], c.first.x), hi_[0] = std::max(hi_[0], c.first.x);
        lo_[1] = std::min(lo_[1], c.first.y), hi_[1] = std::max(hi_[1], c.first.y);
        lo_[2] = std::min(lo_[2], c.first.z), hi_[2] = std::max(hi_[2], c.first.z);
    }
#pragma omp parallel for schedule(dynamic, 64)
    for (int64_t c = 0; c < C; ++c) {
        const auto& v = cells[static_cast<std::size_t>(c)].second;
        uint32_t k = cell_begin_[static_cast<std::size_t>(c)];
        for (uint32_t j : v) {
            order_[k] = j;
            sorted_[k] = points[j];
            ++k;
        }
    }

    // Open addressing with linear probing at load <= 1/2.
    std::size_t cap = 16;
    while (cap < 2 * cells.size()) cap *= 2;
    table_.assign(cap, Slot{0, 0, 0, 0, 0});
    mask_ = cap - 1;
    for (std::size_t c = 0; c < cells.size(); ++c) {
        const CellKey& k = cells[c].first;
        uint64_t s = hash(k.x, k.y, k.z) & mask_;
        while (table_[s].end != 0) s = (s + 1) & mask_;
        table_[s] = Slot{k.x, k.y, k.z, cell_begin_[c], cell_begin_[c + 1]};
    }
}

std::vector<uint32_t> HashGrid::within(const Eigen::Vector3d& q, double r) const {
    std::vector<uint32_t> out;
    for_each_within(q, r, [&](uint32_t j, double) { out.push_back(j); });
    std::sort(out.begin(), out.end());
    return out;
}

} // namespace fluidray::detail
