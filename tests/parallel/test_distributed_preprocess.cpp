// Distributed preprocessing equals single-rank preprocessing: the same particles split over
// K ranks (slabs along x, or scattered at random so that every rank's halo is everything) give
// the same discrete decisions, the same kernels to float precision, and the same image — with
// fluidray's own halo, or with the solver's ghosts (as wide as needed, or thinner and topped
// up), named by owner or by global id, periodic images among them (marked, or not: then one
// rank leaves every ghost out, as several ranks do), and the solver's full or half neighbour
// lists; at 1, 2 and 3 ranks. Bad ghosts fail on every rank with the message of the rank that
// finds them.
#include "fluidray/error.hpp"
#include "fluidray/generate.hpp"
#include "fluidray/preprocess.hpp"
#include "fluidray/render.hpp"
#include "mpi_check.hpp"
#include "parallel/communicator.hpp"
#include "parallel/distributed.hpp"
#include "parallel/preprocess_mpi.hpp"
#include "solver_split.hpp"
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <random>
#include <string>
#include <vector>

using namespace fluidray;
using testing::Lists;

namespace {

using testing::expect;

bool same_bits(float a, float b) {
    return std::memcmp(&a, &b, sizeof a) == 0;
}

// The single-rank frame of `all` with the lists the ranks were given, as one solver rank holds it.
struct SerialFrame {
    testing::Rows rows;
    ParticleFrame frame;
};
SerialFrame serial_frame(const ParticleData& all, Lists lists, double radius_h) {
    SerialFrame s;
    if (lists != Lists::None) s.rows = testing::global_rows(all, radius_h, lists == Lists::Half);
    s.frame = all.frame();
    if (lists != Lists::None) {
        s.frame.neighbour_offsets = ArrayView::of(s.rows.offset.data());
        s.frame.neighbour_indices = ArrayView::of(s.rows.index.data());
        s.frame.neighbour_half = lists == Lists::Half;
        s.frame.neighbour_radius_h = radius_h;
    }
    return s;
}

// Corrupts ghost 0 of the last rank ("owner-index": beyond its owner's particles; "stale": moved;
// with ids, "unknown-id": an id no rank owns; "twice-id": ghost 1 given ghost 0's id;
// "repeated-id": owned particle 0 given the id of rank 0's owned particle 0) and checks that
// every rank fails with the message of the rank that finds it.
void expect_bad_ghosts(testing::SolverFrame& sf, const std::string& bad,
                       const std::vector<int>& owner_of, const PreprocessConfig& cfg,
                       const Communicator& comm) {
    const int culprit = comm.size - 1;
    if (comm.rank == culprit && !sf.owner.empty()) {
        if (bad == "owner-index")
            sf.owner_index[0] =
                static_cast<int32_t>(testing::owned_by(owner_of, sf.owner[0]).size() + 3);
        else if (bad == "unknown-id")
            sf.id[sf.owned] = int64_t{1} << 40;
        else if (bad == "twice-id")
            sf.id[sf.owned + 1] = sf.id[sf.owned];
        else if (bad == "repeated-id")
            sf.id[0] = static_cast<int64_t>(testing::owned_by(owner_of, 0).front());
        else
            sf.data.position[3 * sf.owned] += 1e-3;
    }
    const std::string want = bad == "owner-index"   ? "ghost_owner_index is"
                             : bad == "unknown-id"  ? "but no rank owns a particle with that id"
                             : bad == "twice-id"    ? "two ghosts are one particle"
                             : bad == "repeated-id" ? "with that id too: ids are distinct"
                                                    : "has x = ";
    try {
        preprocess_distributed(sf.frame(), cfg, comm);
        expect(false, "bad ghosts (" + bad + ") are refused");
    } catch (const Error& e) {
        if (comm.rank == 0) std::printf("rank 0: refused as expected: %s\n", e.what());
        // An id owned twice is found where the id lives and told to both owners: rank 0 first.
        const int finder = bad == "repeated-id" ? 0 : culprit;
        expect(e.rank() == finder, "the error names the rank that finds the bad ghost");
        expect(std::string(e.what()).find(want) != std::string::npos,
               "the message says '" + want + "'");
        if (bad == "repeated-id") return;
        const std::size_t at = testing::owned_by(owner_of, culprit).size();
        expect(std::string(e.what()).find("ghost 0 (frame index " + std::to_string(at) + ")") !=
                   std::string::npos,
               "the message names the ghost");
    }
}

} // namespace

int main(int argc, char** argv) {
    MPI_Init(&argc, &argv);
    std::string split = "slabs", ghosts = "none", lists_arg = "none", bad = "none";
    bool periodic = false, unmarked = false, ids = false;
    for (int i = 1; i < argc; ++i) {
        const std::string a = argv[i], v = i + 1 < argc ? argv[i + 1] : "";
        if (a == "--split") split = v;
        if (a == "--ghosts")
            ghosts = v; // none, wide (3 h_max), thin (2 h_max), unknown (2 h_max, width 0)
        if (a == "--lists") lists_arg = v; // none, full, half
        if (a == "--bad") bad = v;         // none, owner-index, stale
        if (a == "--periodic") periodic = true;
        if (a == "--unmarked") unmarked = true; // images not marked periodic, no owners passed
        if (a == "--ids") ids = true;           // global ids (particle_id) instead of owners
    }
    const Lists lists =
        lists_arg == "full" ? Lists::Full : (lists_arg == "half" ? Lists::Half : Lists::None);
    {
        Communicator comm = Communicator::from_fortran(MPI_Comm_c2f(MPI_COMM_WORLD));
        const uint64_t seed = 20261213;
        DamBreakOptions opt;
        opt.h = 0.05;
        opt.h_variation = 0.3;        // variable h: halo and scaling fit must cope
        opt.kinds = split == "slabs"; // scatter: fluidray classifies
        const ParticleData all = generate_dam_break(40000, seed, opt);
        const std::vector<int> owner_of = testing::split_owners(all, split, comm.size, seed);
        const std::vector<std::size_t> mine = testing::owned_by(owner_of, comm.rank);
        double h_max = 0.0;
        for (double h : all.smoothing_length)
            h_max = std::max(h_max, h);
        testing::SolverOptions so;
        so.lists = lists;
        so.periodic_z = periodic;
        so.mark_periodic = !unmarked;
        so.owners = !unmarked && !ids;
        so.ids = ids;
        so.seed = seed;
        if (ghosts != "none") {
            so.ghost_reach = (ghosts == "wide" ? kHaloWidth : 2.0) * h_max;
            so.ghost_width = ghosts == "unknown" ? 0.0 : so.ghost_reach;
        }
        testing::SolverFrame local = testing::solver_frame(all, owner_of, comm.rank, so);

        PreprocessConfig cfg;
        cfg.attribute = "speed";
        cfg.seed = 5;
        if (bad != "none") {
            expect_bad_ghosts(local, bad, owner_of, cfg, comm);
        } else {
            const SerialFrame whole = serial_frame(all, lists, so.list_radius_h);
            const SurfaceModel serial = preprocess(whole.frame, cfg);
            DistributedPreprocessStats ds;
            const SurfaceModel dist = preprocess_distributed(local.frame(), cfg, comm, &ds);
            std::printf(
                "rank %d (%s, ghosts %s%s, lists %s%s, seed %llu): owned %zu, ghosts given %zu; "
                "halo %zu (solver ghosts %zu, rows %s); thick %zu vs %zu, components %zu vs %zu; "
                "bytes sent: "
                "particles %llu, indices %llu, refresh %llu\n",
                comm.rank, split.c_str(), ghosts.c_str(), ids ? " by id" : "", lists_arg.c_str(),
                periodic ? (unmarked ? ", periodic unmarked" : ", periodic") : "",
                static_cast<unsigned long long>(seed), mine.size(),
                local.owner.size(), ds.halo_particles, ds.solver_ghosts,
                ds.solver_rows ? "used" : "not used", dist.thick_count(), serial.thick_count(),
                dist.stats.components, serial.stats.components,
                static_cast<unsigned long long>(ds.particle_bytes),
                static_cast<unsigned long long>(ds.index_bytes),
                static_cast<unsigned long long>(ds.refresh_bytes));
            // Which path ran: the solver's ghosts whenever their owners are named (or their ids
            // given); no particle sent when they are as wide as needed; rows whenever given with
            // ghosts reaching them. One rank leaves every ghost out (all are images there).
            const bool named = ghosts != "none" && !unmarked && comm.size > 1;
            expect((ds.solver_ghosts > 0) == (named && ds.halo_particles > 0),
                   "the solver's ghosts are used when their owners are named");
            expect(ds.ghost_ids == (named && ids), "the owners are resolved from the ids");
            if (ghosts == "wide" && !unmarked)
                expect(ds.particle_bytes == 0, "wide ghosts: no particle sent");
            expect(ds.solver_rows == (lists != Lists::None && named && ghosts != "unknown"),
                   "the solver's rows are used when the ghosts reach them");

            // Discrete decisions.
            expect(dist.stats.particles == serial.stats.particles, "particle count");
            expect(dist.thick_count() == serial.thick_count(), "thick count");
            expect(dist.inner_count() == serial.inner_count(), "inner count");
            expect(dist.stats.boundary_particles == serial.stats.boundary_particles,
                   "boundary count");
            expect(dist.stats.isolated_particles == serial.stats.isolated_particles,
                   "isolated count");
            expect(dist.stats.components == serial.stats.components, "component count");
            expect(dist.stats.scaling_fit == serial.stats.scaling_fit, "scaling fit path");
            // The sampled k_s are sums over neighbours in another order: equal to rounding.
            double coeff_diff =
                dist.stats.scaling_coeffs.size() == serial.stats.scaling_coeffs.size() ? 0.0 : 1.0;
            for (std::size_t k = 0; coeff_diff < 1.0 && k < serial.stats.scaling_coeffs.size(); ++k)
                coeff_diff =
                    std::max(coeff_diff, std::abs(dist.stats.scaling_coeffs[k] -
                                                  serial.stats.scaling_coeffs[k]) /
                                             (std::abs(serial.stats.scaling_coeffs[0]) + 1e-300));
            std::printf("rank %d: scaling fit %s, relative coefficient difference %.3g\n",
                        comm.rank, scaling_fit_name(serial.stats.scaling_fit), coeff_diff);
            // Measured <= 2.2e-13 over np 2 and 3, every split.
            expect(coeff_diff <= 2e-12, "scaling coefficients agree to rounding");
            expect(dist.h_avg == serial.h_avg, "h_avg");
            expect(dist.origin == serial.origin, "origin");

            // Kernels, matched through the source index (global index = rank-ordered
            // concatenation).
            std::vector<std::size_t> global_of;
            {
                // Rebuild every rank's share to map concatenation index -> original index.
                for (int r = 0; r < comm.size; ++r) {
                    const auto s = testing::owned_by(owner_of, r);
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
                    max_rel = std::max(max_rel,
                                       double((a.centre[k] - b.centre[s]).norm() / serial.h_avg));
                    expect(a.attribute[k] == b.attribute[s],
                           "attribute of kernel " + std::to_string(k));
                }
            std::printf("rank %d: kernels unmatched %zu, not bit-identical %zu, max relative "
                        "difference %.3g\n",
                        comm.rank, unmatched, differing_bits, max_rel);
            expect(unmatched == 0, "every distributed kernel is a single-rank thick particle");
            // Measured: bit-identical for np 2 and 3 and every split (max relative difference 0);
            // two float ulps allowed for a k_s rounded the other way.
            expect(max_rel <= 1.2e-7, "kernels agree to float precision");

            // The image in every mode: the single-rank model rendered whole on one rank against
            // the distributed model rendered sort-first in bands and gathered at rank 0.
            Scene s1(serial), s2(dist);
            const AABB b = serial.bounds_all();
            for (RenderMode mode : {RenderMode::Opaque, RenderMode::Shadows, RenderMode::AO,
                                    RenderMode::Transparent}) {
                RenderConfig rc;
                rc.width = 96;
                rc.height = 64;
                rc.mode = mode;
                rc.colour_map = mode != RenderMode::AO;
                const Camera cam = Camera::frame(serial.origin + b.lo.cast<double>(),
                                                 serial.origin + b.hi.cast<double>(),
                                                 double(rc.width) / rc.height);
                const Image i1 = render(s1, cam, rc);
                const Image i2 = render_distributed(s2, cam, rc, comm, nullptr, true);
                if (comm.rank != 0) continue;
                std::size_t px = 0, dp = 0;
                for (std::size_t k = 0; k < i1.rgba.size(); ++k)
                    px += i1.rgba[k] != i2.rgba[k];
                for (std::size_t k = 0; k < i1.depth.size(); ++k)
                    dp += !(i1.depth[k] == i2.depth[k] ||
                            (std::isinf(i1.depth[k]) && std::isinf(i2.depth[k])));
                std::printf(
                    "rank 0: mode %d: channels differing %zu of %zu, depths differing %zu\n",
                    static_cast<int>(mode), px, i1.rgba.size(), dp);
                expect(px == 0 && dp == 0,
                       "distributed image equals the single-rank image in mode " +
                           std::to_string(static_cast<int>(mode)));
            }
        }
    }
    return testing::finish();
}
