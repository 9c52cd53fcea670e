// Smoothing pass with the neighbour cache assembled deterministically from per-thread buffers.
#include "preprocess/smoothing.hpp"
#include <algorithm>
#include <omp.h>

namespace fluidray::detail {

void smooth_positions(Workspace& ws, const NeighbourSearch& search,
                      const PreprocessConfig& config) {
    const std::size_t n = ws.size(), nt = ws.n_thick;
    ws.xs = ws.x; // inner particles do not move
    ws.nb_offset.assign(nt + 1, 0);
    ws.nb_index.clear();
    if (nt == 0) return;

    // Blocks of particles are processed by whichever thread is free; each block's neighbour
    // lists go to that thread's buffer and are copied into place afterwards, so the cache is
    // identical for any thread count.
    constexpr std::size_t B = 256;
    const std::size_t nblocks = (nt + B - 1) / B;
    struct BlockSrc {
        int thread;
        std::size_t start;
    };
    std::vector<BlockSrc> block(nblocks);
    const int threads = omp_get_max_threads();
    std::vector<std::vector<uint32_t>> buf(static_cast<std::size_t>(threads));
    std::vector<uint32_t> count(nt);
    const auto iso_n = static_cast<uint32_t>(std::max(0, config.isolated_neighbours));
    const double rs_units = config.r_smooth;
    // Raw pointers: the neighbour buffer's writes must not force reloads of these.
    const int32_t* comp = ws.component.data();
    const Eigen::Vector3d* X = ws.x.data();
    (void)n;

#pragma omp parallel num_threads(threads)
    {
        const int t = omp_get_thread_num();
        auto& out = buf[static_cast<std::size_t>(t)];
        out.reserve(nt / static_cast<std::size_t>(threads) * 140 + 1024);
#pragma omp for schedule(dynamic, 1)
        for (int64_t bb = 0; bb < static_cast<int64_t>(nblocks); ++bb) {
            const auto b = static_cast<std::size_t>(bb);
            block[b] = {t, out.size()};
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
        }
    }

    for (std::size_t i = 0; i < nt; ++i)
        ws.nb_offset[i + 1] = ws.nb_offset[i] + count[i];
    ws.nb_index.resize(ws.nb_offset[nt]);
#pragma omp parallel for schedule(dynamic, 16)
    for (int64_t bb = 0; bb < static_cast<int64_t>(nblocks); ++bb) {
        const auto b = static_cast<std::size_t>(bb);
        const std::size_t i0 = b * B, i1 = std::min(nt, (b + 1) * B);
        const auto& src = buf[static_cast<std::size_t>(block[b].thread)];
        std::copy(src.begin() + static_cast<std::ptrdiff_t>(block[b].start),
                  src.begin() + static_cast<std::ptrdiff_t>(block[b].start + ws.nb_offset[i1] -
                                                            ws.nb_offset[i0]),
                  ws.nb_index.begin() + ws.nb_offset[i0]);
    }
}

} // namespace fluidray::detail
