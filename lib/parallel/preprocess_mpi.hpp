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

// Extra timings of a distributed preprocessing, wall-clock seconds on this rank.
struct DistributedPreprocessStats {
    double halo_s = 0.0;            // building the halo
    double exchange_s = 0.0;        // refreshing halo copies and merging components
    double gather_s = 0.0;          // all-gathering the model
    std::size_t halo_particles = 0; // halo copies this rank held
};

// Halo width in units of the largest h of the frame: covers every stage's dependency on
// neighbours (1.8 h for the thick boundary, 1.25 h for smoothing, the largest kernel
// semi-axis plus smoothing displacements for the densities).
constexpr double kHaloWidth = 3.0;

// Collective. The full SurfaceModel on every rank (ghosts of `local` are ignored; the halo is
// built from the owned particles of all ranks). Throws Error on every rank alike.
SurfaceModel preprocess_distributed(const ParticleFrame& local, const PreprocessConfig& config,
                                    const Communicator& comm,
                                    DistributedPreprocessStats* stats = nullptr);

} // namespace fluidray
