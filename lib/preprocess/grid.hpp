// Hash grid for fixed-radius neighbour queries with variable radii (paper §4.2 "Build search
// structure"): cell size h_avg, built concurrently on libcuckoo; radii larger than a cell are
// exact because a query visits every cell its ball overlaps.
#pragma once
#include "fluidray/frame.hpp"
#include <Eigen/Core>
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <vector>
#if defined(__SSE2__) && !defined(FLUIDRAY_NO_SIMD)
#include <emmintrin.h>
#endif

namespace fluidray::detail {

class HashGrid {
  public:
    HashGrid() = default;
    // Grid over `points` (copied in cell order, so queries stream memory) with the given
    // cell size (> 0). Built in parallel with OpenMP threads.
    HashGrid(const std::vector<Eigen::Vector3d>& points, double cell);
    // Grid over the first `count` points only (e.g. the thick boundary after regrouping).
    HashGrid(const std::vector<Eigen::Vector3d>& points, double cell, std::size_t count);
    // The same grid after the points were renumbered: `points` are the renumbered points
    // (point j of `other` is now points[to_new[j]]), and only new indices < keep are kept.
    // Equal to HashGrid(points, other.cell(), keep) when those are the first `keep` points,
    // without hashing again (cells are reused, so this is what the regroup step uses).
    HashGrid(const HashGrid& other, const std::vector<Eigen::Vector3d>& points,
             const std::vector<uint32_t>& to_new, std::size_t keep);

    // Calls f(j, distance_squared) for every point j with |p_j - q| <= r (inclusive),
    // q itself included if it is one of the points. Order is deterministic: cells in
    // (z, y, x) order, inside a cell by ascending (x, y, z), coincident points by index.
    template <class F> void for_each_within(const Eigen::Vector3d& q, double r, F&& f) const;

    // As for_each_within, but f returns true to stop the query early; returns whether it did.
    template <class F> bool for_each_within_until(const Eigen::Vector3d& q, double r, F&& f) const;

    // The general form: f(j, distance_squared, p_j) returns true to stop; p_j is the grid's
    // copy of the point (contiguous in memory, cheaper than indexing the caller's array).
    template <class F> bool visit(const Eigen::Vector3d& q, double r, F&& f) const;
    // As visit, but the row of cells through q first (a different, still deterministic
    // order): for queries that stop early, such as counting up to a threshold.
    template <class F> bool visit_centre_first(const Eigen::Vector3d& q, double r, F&& f) const;

    // Indices of the points within r of q (inclusive), ascending.
    std::vector<uint32_t> within(const Eigen::Vector3d& q, double r) const;

    std::size_t size() const { return order_.size(); }
    double cell() const { return cell_; }
    std::size_t cells() const { return cell_begin_.empty() ? 0 : cell_begin_.size() - 1; }

  private:
    void build(const std::vector<Eigen::Vector3d>& points, std::size_t count, double cell);
    // Fills sorted_/fx_.. from order_ (when gather) and the hash table from the cell keys
    // (CSR order).
    void finish(const std::vector<Eigen::Vector3d>& points, const std::vector<int64_t>& keys,
                bool gather);
    // The dense row table (row_start_), when the occupied box is small enough.
    void build_rows();
    // Cell range [begin, end) into order_ for cell (cx, cy, cz); false when absent.
    bool cell_range(int64_t cx, int64_t cy, int64_t cz, uint32_t& begin, uint32_t& end) const;
    static uint64_t hash(int64_t cx, int64_t cy, int64_t cz) {
        uint64_t h = static_cast<uint64_t>(cx) * 0x9E3779B97F4A7C15ull;
        h ^= static_cast<uint64_t>(cy) * 0xC2B2AE3D27D4EB4Full + (h >> 29);
        h ^= static_cast<uint64_t>(cz) * 0x165667B19E3779F9ull + (h >> 32);
        return h ^ (h >> 31);
    }
    // One row of cells (cy, cz) of a query, x clamped to [x0, x1]; f returns true to stop.
    template <class F>
    bool row(int64_t cy, int64_t cz, int64_t x0, int64_t x1, const Eigen::Vector3d& q, double r2,
             double sl, F& f) const;
    template <class F> bool walk(const Eigen::Vector3d& q, double r, bool centre_first, F& f) const;
    // Visits candidates [b, e) of one row; f returns true to stop.
    template <class F>
    bool scan(uint32_t b, uint32_t e, const Eigen::Vector3d& q, double r2, F& f) const;

    double cell_ = 1.0;
    double inv_cell_ = 1.0;
    // Rounding allowance for the cell pruning: points are binned by floor(p / cell) and the
    // pruning compares against cell * c, which may differ by a few ulps of the coordinates.
    double slack_ = 0.0;
    // Compact form built from the concurrent cuckoo map: an open-addressing table of cells
    // into CSR ranges of point indices, so that queries touch no locks. Cells are stored in
    // (z, y, x) order, so the cells of one row of a query are one contiguous range.
    struct Slot {
        int64_t cx, cy, cz;
        uint32_t begin, end; // begin == end == 0 marks an empty slot (cells are never empty)
    };
    std::vector<Slot> table_;
    uint64_t mask_ = 0;
    std::vector<uint32_t> cell_begin_;    // CSR over cells in (z, y, x) order
    std::vector<uint32_t> order_;         // point indices, cell by cell
    std::vector<Eigen::Vector3d> sorted_; // points in order_ order: queries stream memory
    std::vector<float> fx_, fy_, fz_;     // the same as float, for the prefilter
    double max_abs_ = 0.0;                // largest |coordinate| of the points
    int64_t lo_[3] = {0, 0, 0}, hi_[3] = {-1, -1, -1}; // occupied cell bounds
    std::vector<int64_t> cell_key_;                    // 3 per cell (x, y, z), CSR order
    // Dense form of the occupied box when it is small (a few entries per point): for row
    // (y, z) and x offset a in [0, nx], the CSR position of the row's first point in a cell
    // at x >= lo_x + a, so a row's points in cells [x0, x1] are [s[x0 - lo_x], s[x1 + 1 -
    // lo_x]) without a hash probe per cell. Empty when the box is too large (the hash table
    // serves then).
    std::vector<uint32_t> row_start_;
    int64_t row_dim_[3] = {0, 0, 0}; // occupied box in cells

    friend struct GridTestAccess;
};

template <class F>
[[gnu::always_inline]] inline bool HashGrid::scan(uint32_t b, uint32_t e, const Eigen::Vector3d& q,
                                                  double r2, F& f) const {
    // Float prefilter with a threshold widened by the float rounding bound, then the exact
    // double test: same result as a double-only scan, several times fewer cycles.
    const double r = std::sqrt(r2);
    const double m = std::max({max_abs_, std::abs(q.x()), std::abs(q.y()), std::abs(q.z())});
    const double widened = r + 1e-6 * (m + r);
    const float thr = static_cast<float>(widened * widened * (1.0 + 1e-5));
    const float qx = static_cast<float>(q.x()), qy = static_cast<float>(q.y()),
                qz = static_cast<float>(q.z());
    const float *X = fx_.data(), *Y = fy_.data(), *Z = fz_.data();
    const Eigen::Vector3d* P = sorted_.data();
    auto exact = [&](uint32_t k) {
        const double dx = P[k].x() - q.x(), dy = P[k].y() - q.y(), dz = P[k].z() - q.z();
        const double d2 = dx * dx + dy * dy + dz * dz;
        return d2 <= r2 && f(order_[k], d2, P[k]);
    };
    // Blocks of candidates: the prefilter's survivors are first written to a buffer without
    // a branch (about one candidate in five survives, unpredictably), then tested in order.
    constexpr uint32_t kBlock = 128;
    uint32_t buf[kBlock];
    for (uint32_t k0 = b; k0 < e; k0 += kBlock) {
        const uint32_t k1 = std::min(e, k0 + kBlock);
        uint32_t n = 0, k = k0;
#if defined(__SSE2__) && !defined(FLUIDRAY_NO_SIMD)
        const __m128 vx = _mm_set1_ps(qx), vy = _mm_set1_ps(qy), vz = _mm_set1_ps(qz),
                     vt = _mm_set1_ps(thr);
        for (; k + 4 <= k1; k += 4) {
            const __m128 dx = _mm_sub_ps(_mm_loadu_ps(X + k), vx);
            const __m128 dy = _mm_sub_ps(_mm_loadu_ps(Y + k), vy);
            const __m128 dz = _mm_sub_ps(_mm_loadu_ps(Z + k), vz);
            const __m128 d2 =
                _mm_add_ps(_mm_add_ps(_mm_mul_ps(dx, dx), _mm_mul_ps(dy, dy)), _mm_mul_ps(dz, dz));
            const auto mask = static_cast<unsigned>(_mm_movemask_ps(_mm_cmple_ps(d2, vt)));
            for (uint32_t l = 0; l < 4; ++l) {
                buf[n] = k + l;
                n += (mask >> l) & 1u;
            }
        }
#endif
        for (; k < k1; ++k) {
            const float dx = X[k] - qx, dy = Y[k] - qy, dz = Z[k] - qz;
            buf[n] = k;
            n += dx * dx + dy * dy + dz * dz <= thr;
        }
        for (uint32_t t = 0; t < n; ++t)
            if (exact(buf[t])) return true;
    }
    return false;
}

template <class F> void HashGrid::for_each_within(const Eigen::Vector3d& q, double r, F&& f) const {
    for_each_within_until(q, r, [&f](uint32_t j, double d2) {
        f(j, d2);
        return false;
    });
}

template <class F>
bool HashGrid::for_each_within_until(const Eigen::Vector3d& q, double r, F&& f) const {
    return visit(q, r, [&f](uint32_t j, double d2, const Eigen::Vector3d&) { return f(j, d2); });
}

template <class F>
[[gnu::always_inline]] inline bool HashGrid::row(int64_t cy, int64_t cz, int64_t x0, int64_t x1,
                                                 const Eigen::Vector3d& q, double r2, double sl,
                                                 F& f) const {
    // Distance from q to the slab of this row; skips rows the ball does not reach.
    const double zl = static_cast<double>(cz) * cell_ - sl, zh = zl + cell_ + 2 * sl;
    const double dz = q.z() < zl ? zl - q.z() : (q.z() > zh ? q.z() - zh : 0.0);
    const double yl = static_cast<double>(cy) * cell_ - sl, yh = yl + cell_ + 2 * sl;
    const double dy = q.y() < yl ? yl - q.y() : (q.y() > yh ? q.y() - yh : 0.0);
    const double rest = r2 - dz * dz - dy * dy;
    if (rest < 0.0) return false;
    // Narrow the x range to the chord of the ball in this row.
    const double rx = std::sqrt(rest) + sl;
    int64_t a0 = static_cast<int64_t>(std::floor((q.x() - rx) * inv_cell_));
    int64_t a1 = static_cast<int64_t>(std::floor((q.x() + rx) * inv_cell_));
    a0 = std::max(a0, x0);
    a1 = std::min(a1, x1);
    if (a0 > a1) return false;
    // Cells of one row are contiguous in CSR order: one scan over them. (Trimming the end
    // cells to the chord by binary search measured slower than letting the float
    // prefilter reject those points.)
    uint32_t rb = 0, re = 0;
    if (!row_start_.empty()) {
        const uint32_t* s = row_start_.data() +
                            static_cast<std::size_t>((cz - lo_[2]) * row_dim_[1] + (cy - lo_[1])) *
                                static_cast<std::size_t>(row_dim_[0] + 1);
        rb = s[a0 - lo_[0]];
        re = s[a1 + 1 - lo_[0]];
    } else {
        bool any = false;
        for (int64_t cx = a0; cx <= a1; ++cx) {
            uint32_t b, e;
            if (!cell_range(cx, cy, cz, b, e)) continue;
            if (!any) rb = b;
            re = e;
            any = true;
        }
    }
    return rb < re && scan(rb, re, q, r2, f);
}

template <class F>
[[gnu::always_inline]] inline bool HashGrid::walk(const Eigen::Vector3d& q, double r,
                                                  bool centre_first, F& f) const {
    if (order_.empty() || !(r >= 0.0)) return false;
    const double r2 = r * r;
    // Rounding allowance of this query (see slack_), growing with |q| and r.
    const double sl = slack_ + 1e-12 * (std::abs(q.x()) + std::abs(q.y()) + std::abs(q.z()) + r);
    // Cell range of the ball, clamped to the occupied cells so that huge radii stay bounded.
    auto lo_cell = [&](int a) {
        const double c = std::floor((q[a] - r - sl) * inv_cell_);
        return c <= static_cast<double>(lo_[a]) ? lo_[a] : static_cast<int64_t>(c);
    };
    auto hi_cell = [&](int a) {
        const double c = std::floor((q[a] + r + sl) * inv_cell_);
        return c >= static_cast<double>(hi_[a]) ? hi_[a] : static_cast<int64_t>(c);
    };
    const int64_t x0 = lo_cell(0), x1 = hi_cell(0), y0 = lo_cell(1), y1 = hi_cell(1),
                  z0 = lo_cell(2), z1 = hi_cell(2);
    if (x0 > x1 || y0 > y1 || z0 > z1) return false;
    // A ball wider than the occupied cells: scanning everything in CSR order is cheaper and
    // visits points in the same order as the cell walk.
    const double box = static_cast<double>(x1 - x0 + 1) * static_cast<double>(y1 - y0 + 1) *
                       static_cast<double>(z1 - z0 + 1);
    if (box > static_cast<double>(cells()))
        return scan(0, static_cast<uint32_t>(order_.size()), q, r2, f);
    // The row through q holds the most points within r: visited first when asked (queries
    // that stop early stop sooner), then skipped in the regular order.
    int64_t cy_q = y0 - 1, cz_q = z0 - 1;
    if (centre_first) {
        cy_q = static_cast<int64_t>(std::floor(q.y() * inv_cell_));
        cz_q = static_cast<int64_t>(std::floor(q.z() * inv_cell_));
        if (cy_q >= y0 && cy_q <= y1 && cz_q >= z0 && cz_q <= z1) {
            if (row(cy_q, cz_q, x0, x1, q, r2, sl, f)) return true;
        } else {
            cy_q = y0 - 1;
        }
    }
    for (int64_t cz = z0; cz <= z1; ++cz)
        for (int64_t cy = y0; cy <= y1; ++cy) {
            if (cy == cy_q && cz == cz_q) continue;
            if (row(cy, cz, x0, x1, q, r2, sl, f)) return true;
        }
    return false;
}

template <class F> bool HashGrid::visit(const Eigen::Vector3d& q, double r, F&& f) const {
    return walk(q, r, false, f);
}

template <class F>
bool HashGrid::visit_centre_first(const Eigen::Vector3d& q, double r, F&& f) const {
    return walk(q, r, true, f);
}

inline bool HashGrid::cell_range(int64_t cx, int64_t cy, int64_t cz, uint32_t& begin,
                                 uint32_t& end) const {
    uint64_t s = hash(cx, cy, cz) & mask_;
    for (;;) {
        const Slot& slot = table_[s];
        if (slot.end == 0) return false;
        if (slot.cx == cx && slot.cy == cy && slot.cz == cz) {
            begin = slot.begin;
            end = slot.end;
            return true;
        }
        s = (s + 1) & mask_;
    }
}

// All-particle neighbourhoods of the workspace's particles: the solver's CSR rows (filtered by
// distance) for particles that have one, hash grid queries for the others. Particle i of the
// workspace is frame particle source[i]; to_ws maps frame indices back.
class NeighbourSearch {
  public:
    NeighbourSearch(const std::vector<Eigen::Vector3d>& x, const HashGrid* grid)
        : x_(x), grid_(grid) {}
    // Use the frame's rows for frame particles [0, rows).
    void use_rows(const ArrayView& offsets, const ArrayView& indices, std::size_t rows,
                  const uint32_t* source, const uint32_t* to_ws) {
        off_ = offsets, idx_ = indices, rows_ = rows, source_ = source, to_ws_ = to_ws;
    }
    void set_grid(const HashGrid* grid) { grid_ = grid; }
    bool has_row(uint32_t i) const { return rows_ > 0 && frame_index(i) < rows_; }

    // Calls f(j, d2) for every particle j with |x_j - x_i| <= r, i itself included once.
    template <class F> void for_each_within(uint32_t i, double r, F&& f) const {
        for_each_within_until(i, r, [&f](uint32_t j, double d2) {
            f(j, d2);
            return false;
        });
    }

    // As for_each_within; f returns true to stop early. Returns whether it stopped.
    template <class F> bool for_each_within_until(uint32_t i, double r, F&& f) const {
        return visit(i, r,
                     [&f](uint32_t j, double d2, const Eigen::Vector3d&) { return f(j, d2); });
    }

    // As for_each_within_until, in an order that finds close particles first.
    template <class F> bool for_each_within_until_centre_first(uint32_t i, double r, F&& f) const {
        if (!has_row(i))
            return grid_->visit_centre_first(
                x_[i], r, [&f](uint32_t j, double d2, const Eigen::Vector3d&) { return f(j, d2); });
        return for_each_within_until(i, r, f);
    }

    // The general form: f(j, d2, x_j) returns true to stop.
    template <class F> bool visit(uint32_t i, double r, F&& f) const {
        if (!has_row(i)) return grid_->visit(x_[i], r, f);
        const Eigen::Vector3d& q = x_[i];
        const double r2 = r * r;
        if (f(i, 0.0, q)) return true;
        const std::size_t fi = frame_index(i);
        const auto b = off_.get_int(fi), e = off_.get_int(fi + 1);
        for (auto k = b; k < e; ++k) {
            const auto jf = static_cast<std::size_t>(idx_.get_int(static_cast<std::size_t>(k)));
            const uint32_t j = to_ws_ ? to_ws_[jf] : static_cast<uint32_t>(jf);
            if (j == i) continue;
            const Eigen::Vector3d& p = x_[j];
            const double dx = p.x() - q.x(), dy = p.y() - q.y(), dz = p.z() - q.z();
            const double d2 = dx * dx + dy * dy + dz * dz;
            if (d2 <= r2 && f(j, d2, p)) return true;
        }
        return false;
    }

  private:
    std::size_t frame_index(uint32_t i) const { return source_ ? source_[i] : i; }
    const std::vector<Eigen::Vector3d>& x_;
    const HashGrid* grid_ = nullptr;
    ArrayView off_, idx_;
    std::size_t rows_ = 0;
    const uint32_t* source_ = nullptr;
    const uint32_t* to_ws_ = nullptr;
};

} // namespace fluidray::detail
