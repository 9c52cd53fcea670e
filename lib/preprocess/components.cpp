// Concurrent union-find (link the larger root under the smaller with CAS) over thick-boundary
// pairs found in the thick-only hash grid.
#include "preprocess/components.hpp"
#include <atomic>
#include <memory>

namespace fluidray::detail {

namespace {

// Roots are always the smallest index of their set, because a union links the larger root
// under the smaller one; so the final labelling is independent of the order of unions.
class UnionFind {
  public:
    explicit UnionFind(std::size_t n) : p_(new std::atomic<uint32_t>[n]) {
        for (std::size_t i = 0; i < n; ++i)
            p_[i].store(static_cast<uint32_t>(i), relaxed);
    }
    uint32_t find(uint32_t x) const {
        for (;;) {
            uint32_t p = p_[x].load(relaxed);
            if (p == x) return x;
            const uint32_t g = p_[p].load(relaxed);
            // Path halving: g is an ancestor of x, so pointing x at it is always safe.
            if (g != p) p_[x].compare_exchange_weak(p, g, relaxed);
            x = g;
        }
    }
    void unite(uint32_t a, uint32_t b) {
        for (;;) {
            a = find(a);
            b = find(b);
            if (a == b) return;
            if (a < b) std::swap(a, b);
            uint32_t expected = a; // a is the larger root: link it under b
            if (p_[a].compare_exchange_strong(expected, b, std::memory_order_acq_rel)) return;
        }
    }

  private:
    static constexpr auto relaxed = std::memory_order_relaxed;
    std::unique_ptr<std::atomic<uint32_t>[]> p_;
};

} // namespace

std::size_t connected_components(Workspace& ws, const HashGrid& thick_grid,
                                 const PreprocessConfig& config) {
    const std::size_t n = ws.n_thick;
    ws.component.assign(ws.size(), -1);
    if (n == 0) return 0;
    UnionFind uf(n);
    const double rc = config.r_component;
#pragma omp parallel for schedule(dynamic, 512)
    for (int64_t ii = 0; ii < static_cast<int64_t>(n); ++ii) {
        const auto i = static_cast<uint32_t>(ii);
        // Pairs where h_j > h_i and the distance exceeds r_cc h_i are found from j's side only.
        // Each pair is united once: by the smaller index, unless only the larger one sees it.
        thick_grid.for_each_within(ws.x[i], rc * ws.h[i], [&](uint32_t j, double d2) {
            if (j == i) return;
            const double rj = rc * ws.h[j];
            if (j > i || d2 > rj * rj) uf.unite(i, j);
        });
    }
    std::size_t count = 0;
    for (std::size_t i = 0; i < n; ++i) {
        const uint32_t r = uf.find(static_cast<uint32_t>(i));
        ws.component[i] = static_cast<int32_t>(r);
        count += r == i;
    }
    return count;
}

} // namespace fluidray::detail
