// Distributed preprocessing equals single-rank preprocessing: the same particles split over
// K ranks (slabs along x, or scattered at random so that every rank's halo is everything) give
// the same discrete decisions, the same kernels to float precision, and the same image.
#include "fluidray/error.hpp"
#include "fluidray/generate.hpp"
#include "fluidray/preprocess.hpp"
#include "fluidray/render.hpp"
#include "parallel/communicator.hpp"
#include "parallel/distributed.hpp"
#include "parallel/preprocess_mpi.hpp"
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <random>
#include <string>
#include <vector>

using namespace fluidray;

namespace {

int failures = 0;
void expect(bool ok, const std::string& what) {
    if (!ok) {
        ++failures;
        std::fprintf(stderr, "FAILED: %s\n", what.c_str());
    }
}

// The owned share of `all` on `rank`: particle indices of this rank, in ascending order.
std::vector<std::size_t> share(const ParticleData& all, const std::string& split, int rank,
                               int size, uint64_t seed) {
    std::vector<std::size_t> mine;
    const std::size_t n = all.count();
    if (split == "onerank") { // everything on the last rank, the others own nothing
        if (rank == size - 1)
            for (std::size_t i = 0; i < n; ++i)
                mine.push_back(i);
        return mine;
    }
    if (split == "scatter") {
        std::mt19937_64 rng(seed);
        for (std::size_t i = 0; i < n; ++i)
            if (static_cast<int>(rng() % static_cast<uint64_t>(size)) == rank) mine.push_back(i);
        return mine;
    }
    double lo = 1e300, hi = -1e300;
    for (std::size_t i = 0; i < n; ++i)
        lo = std::min(lo, all.position[3 * i]), hi = std::max(hi, all.position[3 * i]);
    for (std::size_t i = 0; i < n; ++i) {
        int r = static_cast<int>((all.position[3 * i] - lo) / (hi - lo + 1e-12) * size);
        if (std::min(r, size - 1) == rank) mine.push_back(i);
    }
    return mine;
}

ParticleData subset(const ParticleData& all, const std::vector<std::size_t>& idx) {
    ParticleData d;
    d.attribute_names = all.attribute_names;
    d.attributes.resize(all.attributes.size());
    for (std::size_t i : idx) {
        for (int c = 0; c < 3; ++c)
            d.position.push_back(all.position[3 * i + c]);
        if (!all.velocity.empty())
            for (int c = 0; c < 3; ++c)
                d.velocity.push_back(all.velocity[3 * i + c]);
        if (!all.smoothing_length.empty()) d.smoothing_length.push_back(all.smoothing_length[i]);
        if (!all.kind.empty()) d.kind.push_back(all.kind[i]);
        for (std::size_t a = 0; a < all.attributes.size(); ++a)
            d.attributes[a].push_back(all.attributes[a][i]);
    }
    return d;
}

bool same_bits(float a, float b) {
    return std::memcmp(&a, &b, sizeof a) == 0;
}

} // namespace

int main(int argc, char** argv) {
    MPI_Init(&argc, &argv);
    std::string split = "slabs";
    for (int i = 1; i + 1 < argc; ++i)
        if (std::string(argv[i]) == "--split") split = argv[i + 1];
    {
        Communicator comm = Communicator::from_fortran(MPI_Comm_c2f(MPI_COMM_WORLD));
        const uint64_t seed = 20261213;
        DamBreakOptions opt;
        opt.h = 0.05;
        opt.h_variation = 0.3;        // variable h: halo and scaling fit must cope
        opt.kinds = split == "slabs"; // scatter: fluidray classifies
        const ParticleData all = generate_dam_break(40000, seed, opt);
        const std::vector<std::size_t> mine = share(all, split, comm.rank, comm.size, seed);
        const ParticleData local = subset(all, mine);

        PreprocessConfig cfg;
        cfg.attribute = "speed";
        cfg.seed = 5;
        const SurfaceModel serial = preprocess(all.frame(), cfg);
        DistributedPreprocessStats ds;
        const SurfaceModel dist = preprocess_distributed(local.frame(), cfg, comm, &ds);
        std::printf("rank %d (%s, seed %llu): owned %zu halo %zu; thick %zu vs %zu, components %zu "
                    "vs %zu\n",
                    comm.rank, split.c_str(), static_cast<unsigned long long>(seed), mine.size(),
                    ds.halo_particles, dist.thick_count(), serial.thick_count(),
                    dist.stats.components, serial.stats.components);

        // Discrete decisions.
        expect(dist.stats.particles == serial.stats.particles, "particle count");
        expect(dist.thick_count() == serial.thick_count(), "thick count");
        expect(dist.inner_count() == serial.inner_count(), "inner count");
        expect(dist.stats.boundary_particles == serial.stats.boundary_particles, "boundary count");
        expect(dist.stats.isolated_particles == serial.stats.isolated_particles, "isolated count");
        expect(dist.stats.components == serial.stats.components, "component count");
        expect(dist.stats.scaling_fit == serial.stats.scaling_fit, "scaling fit path");
        // The sampled k_s are sums over neighbours in another order: equal to rounding.
        double coeff_diff =
            dist.stats.scaling_coeffs.size() == serial.stats.scaling_coeffs.size() ? 0.0 : 1.0;
        for (std::size_t k = 0; coeff_diff < 1.0 && k < serial.stats.scaling_coeffs.size(); ++k)
            coeff_diff =
                std::max(coeff_diff,
                         std::abs(dist.stats.scaling_coeffs[k] - serial.stats.scaling_coeffs[k]) /
                             (std::abs(serial.stats.scaling_coeffs[0]) + 1e-300));
        std::printf("rank %d: scaling fit %s, relative coefficient difference %.3g\n", comm.rank,
                    scaling_fit_name(serial.stats.scaling_fit), coeff_diff);
        // Measured <= 2.2e-13 over np 2 and 3, every split.
        expect(coeff_diff <= 2e-12, "scaling coefficients agree to rounding");
        expect(dist.h_avg == serial.h_avg, "h_avg");
        expect(dist.origin == serial.origin, "origin");

        // Kernels, matched through the source index (global index = rank-ordered concatenation).
        std::vector<std::size_t> global_of;
        {
            // Rebuild every rank's share to map concatenation index -> original index.
            for (int r = 0; r < comm.size; ++r) {
                const auto s = share(all, split, r, comm.size, seed);
                global_of.insert(global_of.end(), s.begin(), s.end());
            }
        }
        std::vector<long> serial_slot(all.count(), -1);
        for (std::size_t k = 0; k < serial.thick_count(); ++k)
            serial_slot[serial.source_index[k]] = static_cast<long>(k);
        std::size_t unmatched = 0, differing_bits = 0;
        double max_rel = 0.0;
        if (dist.thick_count() == serial.thick_count())
            for (std::size_t k = 0; k < dist.thick_count(); ++k) {
                const long s = serial_slot[global_of[dist.source_index[k]]];
                if (s < 0) {
                    ++unmatched;
                    continue;
                }
                const auto& a = dist;
                const auto& b = serial;
                bool bits = same_bits(a.coeff[k], b.coeff[s]);
                for (int c = 0; c < 3; ++c)
                    bits = bits && same_bits(a.centre[k][c], b.centre[s][c]);
                for (int c = 0; c < 9; ++c)
                    bits = bits && same_bits(a.G[k](c), b.G[s](c));
                differing_bits += !bits;
                max_rel = std::max(max_rel, std::abs(double(a.coeff[k]) - b.coeff[s]) /
                                                std::abs(double(b.coeff[s])));
                max_rel = std::max(max_rel, double((a.G[k] - b.G[s]).norm() / b.G[s].norm()));
                max_rel =
                    std::max(max_rel, double((a.centre[k] - b.centre[s]).norm() / serial.h_avg));
                expect(a.attribute[k] == b.attribute[s],
                       "attribute of kernel " + std::to_string(k));
            }
        std::printf(
            "rank %d: kernels unmatched %zu, not bit-identical %zu, max relative difference %.3g\n",
            comm.rank, unmatched, differing_bits, max_rel);
        expect(unmatched == 0, "every distributed kernel is a single-rank thick particle");
        // Measured: bit-identical for np 2 and 3 and every split (max relative difference 0);
        // two float ulps allowed for a k_s rounded the other way.
        expect(max_rel <= 1.2e-7, "kernels agree to float precision");

        // The image in every mode: the single-rank model rendered whole on one rank against
        // the distributed model rendered sort-first in bands and gathered at rank 0.
        Scene s1(serial), s2(dist);
        const AABB b = serial.bounds_all();
        for (RenderMode mode :
             {RenderMode::Opaque, RenderMode::Shadows, RenderMode::AO, RenderMode::Transparent}) {
            RenderConfig rc;
            rc.width = 96;
            rc.height = 64;
            rc.mode = mode;
            rc.colour_map = mode != RenderMode::AO;
            const Camera cam =
                Camera::frame(serial.origin + b.lo.cast<double>(),
                              serial.origin + b.hi.cast<double>(), double(rc.width) / rc.height);
            const Image i1 = render(s1, cam, rc);
            const Image i2 = render_distributed(s2, cam, rc, comm, nullptr, true);
            if (comm.rank != 0) continue;
            std::size_t px = 0, dp = 0;
            for (std::size_t k = 0; k < i1.rgba.size(); ++k)
                px += i1.rgba[k] != i2.rgba[k];
            for (std::size_t k = 0; k < i1.depth.size(); ++k)
                dp += !(i1.depth[k] == i2.depth[k] ||
                        (std::isinf(i1.depth[k]) && std::isinf(i2.depth[k])));
            std::printf("rank 0: mode %d: channels differing %zu of %zu, depths differing %zu\n",
                        static_cast<int>(mode), px, i1.rgba.size(), dp);
            expect(px == 0 && dp == 0, "distributed image equals the single-rank image in mode " +
                                           std::to_string(static_cast<int>(mode)));
        }
    }
    int local_fail = failures, any = 0;
    MPI_Allreduce(&local_fail, &any, 1, MPI_INT, MPI_SUM, MPI_COMM_WORLD);
    MPI_Finalize();
    if (any) std::fprintf(stderr, "%d failed check(s)\n", any);
    return any ? 1 : 0;
}
