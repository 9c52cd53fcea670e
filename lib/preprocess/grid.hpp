// Hash grid for fixed-radius neighbour queries with variable radii (paper §4.2 "Build search
// structure"): cell size h_avg, built concurrently on libcuckoo; radii larger than a cell are
// exact because a query visits every cell its ball overlaps.
#pragma once
#include <Eigen/Core>
#include <cmath>
#include <cstdint>
#include <vector>

namespace fluidray::detail {

class HashGrid {
  public:
    HashGrid() = default;
    // Grid over `points` (kept by reference: they must outlive the grid) with the given
    // cell size (> 0). Built in parallel with OpenMP threads.
    HashGrid(const std::vector<Eigen::Vector3d>& points, double cell);

    // Calls f(j, distance_squared) for every point j with |p_j - q| <= r (inclusive),
    // q itself included if it is one of the points. Order is deterministic.
    template <class F> void for_each_within(const Eigen::Vector3d& q, double r, F&& f) const;

    // Indices of the points within r of q (inclusive), ascending.
    std::vector<uint32_t> within(const Eigen::Vector3d& q, double r) const;

    std::size_t size() const { return points_ ? points_->size() : 0; }
    double cell() const { return cell_; }

  private:
    // Cell range [begin, end) into order_ for cell (cx, cy, cz); empty when absent.
    bool cell_range(int64_t cx, int64_t cy, int64_t cz, uint32_t& begin, uint32_t& end) const;

    const std::vector<Eigen::Vector3d>* points_ = nullptr;
    double cell_ = 1.0;
    // Compact form built from the concurrent cuckoo map: an open-addressing table of cells
    // into CSR ranges of point indices, so that queries touch no locks.
    struct Slot {
        int64_t cx, cy, cz;
        uint32_t begin, end;
    };
    std::vector<Slot> table_;
    uint64_t mask_ = 0;
    std::vector<uint32_t> order_;

    friend struct GridTestAccess;
};

template <class F>
void HashGrid::for_each_within(const Eigen::Vector3d& q, double r, F&& f) const {
    if (!points_ || points_->empty()) return;
    const double inv = 1.0 / cell_;
    const int64_t x0 = static_cast<int64_t>(std::floor((q.x() - r) * inv));
    const int64_t x1 = static_cast<int64_t>(std::floor((q.x() + r) * inv));
    const int64_t y0 = static_cast<int64_t>(std::floor((q.y() - r) * inv));
    const int64_t y1 = static_cast<int64_t>(std::floor((q.y() + r) * inv));
    const int64_t z0 = static_cast<int64_t>(std::floor((q.z() - r) * inv));
    const int64_t z1 = static_cast<int64_t>(std::floor((q.z() + r) * inv));
    const double r2 = r * r;
    const auto& P = *points_;
    for (int64_t cz = z0; cz <= z1; ++cz)
        for (int64_t cy = y0; cy <= y1; ++cy)
            for (int64_t cx = x0; cx <= x1; ++cx) {
                uint32_t b, e;
                if (!cell_range(cx, cy, cz, b, e)) continue;
                for (uint32_t k = b; k < e; ++k) {
                    const uint32_t j = order_[k];
                    const double d2 = (P[j] - q).squaredNorm();
                    if (d2 <= r2) f(j, d2);
                }
            }
}

} // namespace fluidray::detail
