// SolverRows: half neighbour lists expanded into full rows (a CSR transpose plus the rows).
#include "preprocess/rows.hpp"
#include "core/row_entries.hpp"
#include "fluidray/error.hpp"
#include <atomic>
#include <limits>
#include <sstream>

namespace fluidray::detail {

namespace {

// Calls fn(r, j) for every entry j != r of every owned row r.
template <class Fn> void for_each_pair(const ParticleFrame& f, Fn&& fn) {
    for_each_row_entry(f, [&](std::size_t r, int64_t, int64_t j) {
        if (static_cast<std::size_t>(j) != r) fn(r, static_cast<std::size_t>(j));
    });
}

// The first row (lowest index) listing a particle twice, named: a pair in both of its rows.
[[noreturn]] void fail_twice(const std::vector<int64_t>& offset, const std::vector<int32_t>& index,
                             std::size_t total) {
    std::vector<uint32_t> stamp(total, std::numeric_limits<uint32_t>::max());
    for (std::size_t i = 0; i + 1 < offset.size(); ++i)
        for (int64_t k = offset[i]; k < offset[i + 1]; ++k) {
            const auto j = static_cast<std::size_t>(index[static_cast<std::size_t>(k)]);
            if (stamp[j] == static_cast<uint32_t>(i)) {
                std::ostringstream s;
                s << "neighbour lists: particles " << i << " and " << j
                  << " list each other, but neighbour_half says each pair is in one of its two "
                     "rows only (a full list? then leave neighbour_half 0)";
                throw Error(Stage::Input, s.str());
            }
            stamp[j] = static_cast<uint32_t>(i);
        }
    throw Error(Stage::Input, "neighbour lists: a pair is listed in both of its rows");
}

} // namespace

SolverRows::SolverRows(const ParticleFrame& f)
    : offsets_(f.neighbour_offsets), indices_(f.neighbour_indices) {
    if (!f.neighbour_half) return;
    if (f.total() > static_cast<std::size_t>(std::numeric_limits<int32_t>::max()))
        throw Error(Stage::Input, "half neighbour lists are expanded for at most 2^31 - 1 "
                                  "particles per rank");
    const std::size_t n = f.count;
    // Row lengths: each pair (r, j) counts in row r, and in row j when j is owned (a ghost has
    // no row).
    offset_.assign(n + 1, 0);
    for_each_pair(f, [&](std::size_t r, std::size_t j) {
        ++offset_[r + 1];
        if (j < n) ++offset_[j + 1];
    });
    for (std::size_t i = 0; i < n; ++i)
        offset_[i + 1] += offset_[i];
    index_.resize(static_cast<std::size_t>(offset_[n]));
    // The other direction first (r ascending): a scatter, in one pass.
    std::vector<int64_t> next(offset_.begin(), offset_.end() - 1);
    for_each_pair(f, [&](std::size_t r, std::size_t j) {
        if (j < n) index_[static_cast<std::size_t>(next[j]++)] = static_cast<int32_t>(r);
    });
    // Then each row's own entries, row by row in parallel. A pair listed in both of its rows
    // would now be twice in each: the row's entries of the other direction are stamped and
    // every own entry looked up.
    std::atomic<bool> twice{false};
    const auto rows = static_cast<int64_t>(n);
#pragma omp parallel
    {
        std::vector<uint32_t> stamp(f.total(), std::numeric_limits<uint32_t>::max());
        const char* data = static_cast<const char*>(f.neighbour_indices.data);
        const std::ptrdiff_t stride = f.neighbour_indices.element_stride();
        const bool wide = f.neighbour_indices.type == ScalarType::Int64;
#pragma omp for schedule(dynamic, 1024)
        for (int64_t rr = 0; rr < rows; ++rr) {
            const auto r = static_cast<std::size_t>(rr);
            for (int64_t k = offset_[r]; k < next[r]; ++k)
                stamp[static_cast<std::size_t>(index_[static_cast<std::size_t>(k)])] =
                    static_cast<uint32_t>(r);
            int64_t out = next[r];
            const int64_t b = f.neighbour_offsets.get_int(r),
                          e = f.neighbour_offsets.get_int(r + 1);
            for (int64_t k = b; k < e; ++k) {
                const auto j = static_cast<std::size_t>(
                    wide ? *reinterpret_cast<const int64_t*>(data + k * stride)
                         : *reinterpret_cast<const int32_t*>(data + k * stride));
                if (j == r) continue;
                if (stamp[j] == static_cast<uint32_t>(r))
                    twice.store(true, std::memory_order_relaxed);
                index_[static_cast<std::size_t>(out++)] = static_cast<int32_t>(j);
            }
        }
    }
    if (twice.load()) fail_twice(offset_, index_, f.total()); // names the lowest row
    offsets_ = ArrayView::of(offset_.data());
    indices_ = index_.empty() ? ArrayView{offset_.data(), ScalarType::Int32, 0, 1}
                              : ArrayView::of(index_.data());
}

} // namespace fluidray::detail
