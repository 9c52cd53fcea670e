// Distributed preprocessing (SPEC "Distribution"): every rank preprocesses its owned particles
// with a halo of its neighbours' particles; halo copies are refreshed from their owners after
// each stage, components are merged across ranks, the scaling fit is made from the gathered
// sample, and the owned parts of the model are all-gathered. Every discrete decision (kinds,
// thick boundary, components, the scaling sample) equals the single-rank one; sums may run in
// another order, so values agree to rounding (in practice the float model is bit-identical).
#pragma once
#include "communicator.hpp"
#include "fluidray/preprocess.hpp"

namespace fluidray {

// Extra figures of a distributed preprocessing: wall-clock seconds and copies on this rank,
// bytes summed over all ranks (payload each rank sent).
struct DistributedPreprocessStats {
    double halo_s = 0.0;            // building the halo
    double exchange_s = 0.0;        // refreshing halo copies and merging components
    double gather_s = 0.0;          // all-gathering the model
    std::size_t halo_particles = 0; // halo copies this rank held
    std::size_t solver_ghosts = 0;  // of them, the solver's ghosts (copied, not exchanged)
    bool solver_rows = false;       // this rank's stages read the solver's neighbour rows
    bool ghost_ids = false;         // the ghosts' owners were resolved from particle_id
    uint64_t particle_bytes = 0;    // particles sent to build the halo
    uint64_t index_bytes = 0;       // ghost indices or ids, their checks and the domains' cells
    uint64_t refresh_bytes = 0;     // values of halo copies refreshed after the stages
};

// Where the halo comes from.
enum class HaloSource : int {
    // The solver's ghosts when every rank that has ghosts names their owners, topped up with
    // the particles they miss; else as Own.
    SolverGhosts = 0,
    Own = 1, // the ghosts are ignored: owners send every copy
};

// Halo width in units of the largest h of the frame: covers every stage's dependency on
// neighbours (1.8 h for the thick boundary, 1.25 h for smoothing, the largest kernel
// semi-axis plus smoothing displacements for the densities).
constexpr double kHaloWidth = 3.0;

// One rank: the solver's memory as it is (zero copy without ghosts), but every ghost left out, marked
// periodic or not: at one rank a ghost can only be another copy of an owned particle, a
// periodic image, and images are left out at every rank count (a closed periodic face, the same
// image at 1, 2, 3 ranks). Validates `local` unless config.validated.
SurfaceModel preprocess_one_rank(const ParticleFrame& local, const PreprocessConfig& config);

// Collective. The full SurfaceModel on every rank, with the halo from `source` (build_halo;
// periodic images among the ghosts are left out, FrameWithoutImages; ghosts given by
// particle_id have their owners resolved first, GhostOwnersFromIds). The solver's neighbour
// rows are used (config.use_solver_neighbours) on ranks whose ghost layer reaches every
// neighbour a row must hold. One rank: preprocess_one_rank. Throws Error on every rank alike.
SurfaceModel preprocess_distributed(const ParticleFrame& local, const PreprocessConfig& config,
                                    const Communicator& comm,
                                    DistributedPreprocessStats* stats = nullptr,
                                    HaloSource source = HaloSource::SolverGhosts);

} // namespace fluidray
