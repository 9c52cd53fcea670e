// Smoothing pass with the neighbour cache assembled deterministically from per-block buffers.
#include "preprocess/smoothing.hpp"
#include <algorithm>
#include <mutex>
#include <omp.h>

namespace fluidray::detail {

void smooth_positions(Workspace& ws, const NeighbourSearch& search,
                      const PreprocessConfig& config) {
    const std::size_t nt = ws.n_thick;
    ws.xs = ws.x; // inner particles do not move
    ws.nb_offset.assign(nt + 1, 0);
    ws.nb_index.clear();
    if (nt == 0) return;

    // Blocks of B particles are processed by whichever thread is free. A block's neighbour
    // lists go to a buffer of its own, which is copied into place as soon as every block
    // before it is done (by the thread that completes that prefix) and then reused for a
    // later block, so the cache is identical for any thread count and only the cache itself
    // is new memory. (With one buffer per thread, as large as its share of the cache, first
    // touch of twice the cache's memory kept the stage from scaling to two threads.)
    constexpr std::size_t B = 256;
    const std::size_t nblocks = (nt + B - 1) / B;
    // About 130 neighbours a particle at the paper's spacing: reserved, not touched, so that
    // the cache rarely grows by copying.
    ws.nb_index.reserve(nt * 140);
    std::vector<std::vector<uint32_t>> finished(nblocks); // done, waiting for the blocks before
    std::vector<std::vector<uint32_t>> spare;             // emptied buffers
    std::vector<uint8_t> done(nblocks, 0);
    std::size_t copied = 0; // blocks [0, copied) are in the cache
    std::mutex lock;        // guards the four above and the cache's size
    std::vector<uint32_t> count(nt);
    const auto iso_n = static_cast<uint32_t>(std::max(0, config.isolated_neighbours));
    const double rs_units = config.r_smooth;
    // Raw pointers: the neighbour buffer's writes must not force reloads of these.
    const int32_t* comp = ws.component.data();
    const Eigen::Vector3d* X = ws.x.data();

#pragma omp parallel for schedule(dynamic, 1)
    for (int64_t bb = 0; bb < static_cast<int64_t>(nblocks); ++bb) {
        const auto b = static_cast<std::size_t>(bb);
        std::vector<uint32_t> out;
        {
            const std::lock_guard<std::mutex> g(lock);
            if (!spare.empty()) {
                out.swap(spare.back());
                spare.pop_back();
            }
        }
        out.clear();
        const std::size_t i_end = std::min(nt, (b + 1) * B);
        for (std::size_t ii = b * B; ii < i_end; ++ii) {
            const auto i = static_cast<uint32_t>(ii);
            const double rs = rs_units * ws.h[i];
            const double rs2 = rs * rs, inv_rs2 = 1.0 / rs2;
            const int32_t ci = comp[i];
            const std::size_t before = out.size();
            double wsum = 0.0;
            Eigen::Vector3d acc = Eigen::Vector3d::Zero();
            const Eigen::Vector3d xi = X[i];
            search.visit(i, rs, [&](uint32_t j, double d2, const Eigen::Vector3d& p) {
                if (j == i) return false;
                out.push_back(j);
                const int32_t cj = comp[j];
                // w_ij = 1 - (d / r_s)^3 for d < r_s, same component or j inner (eq. 5).
                if ((cj != ci && cj != -1) || !(d2 < rs2)) return false;
                const double q2 = d2 * inv_rs2;
                const double w = 1.0 - q2 * std::sqrt(q2);
                wsum += w;
                acc += w * (p - xi);
                return false;
            });
            count[i] = static_cast<uint32_t>(out.size() - before);
            // w_ii = 1 with offset 0; offsets keep precision for huge coordinates.
            wsum += 1.0;
            const double lambda =
                ws.neighbours_h[i] < iso_n ? config.lambda_isolated : config.lambda;
            ws.xs[i] = xi + lambda * (acc / wsum);
        }

        const std::lock_guard<std::mutex> g(lock);
        finished[b].swap(out);
        done[b] = 1;
        for (; copied < nblocks && done[copied]; ++copied) {
            const std::size_t i0 = copied * B, i1 = std::min(nt, (copied + 1) * B);
            for (std::size_t i = i0; i < i1; ++i)
                ws.nb_offset[i + 1] = ws.nb_offset[i] + count[i];
            ws.nb_index.resize(ws.nb_offset[i1]);
            std::copy(finished[copied].begin(), finished[copied].end(),
                      ws.nb_index.begin() + ws.nb_offset[i0]);
            spare.push_back(std::move(finished[copied]));
        }
    }
}

} // namespace fluidray::detail
