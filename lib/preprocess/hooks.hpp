// Points between the preprocessing stages where distributed preprocessing (lib/parallel)
// refreshes halo copies from their owners; the serial pipeline runs with no hooks.
#pragma once
#include "preprocess/workspace.hpp"
#include <cstdint>
#include <vector>

namespace fluidray::detail {

class PreprocessHooks {
  public:
    virtual ~PreprocessHooks() = default;
    // After classification, before regrouping (ws.source maps to frame indices): kinds,
    // neighbour counts and thick flags of halo copies.
    virtual void after_boundary(Workspace& ws, std::vector<uint8_t>& thick) = 0;
    // After the local union-find (ws regrouped): merge labels across ranks.
    virtual void after_components(Workspace& ws) = 0;
    // After smoothing: smoothed positions of halo copies.
    virtual void after_smoothing(Workspace& ws) = 0;
    // The scaling curve from this rank's sampled pairs (key, h, ks), each rank's sample being
    // its own best candidates by key; the hook picks the global sample and fits.
    virtual ScalingCurve fit_scaling(const Workspace& ws, const std::vector<uint64_t>& keys,
                                     const std::vector<double>& h, const std::vector<double>& ks,
                                     const PreprocessConfig& config) = 0;
    // After the kernels: G and degenerate flags of halo copies.
    virtual void after_kernels(Workspace& ws) = 0;
};

// preprocess() with hooks (nullptr = serial).
SurfaceModel preprocess_with(const ParticleFrame& frame, const PreprocessConfig& config,
                             PreprocessHooks* hooks);

// Canonical sampling key of a position (relative to the model origin) for the scaling sample:
// the same particle gets the same key on any rank count.
uint64_t sample_key(const Eigen::Vector3d& x, uint64_t seed);

} // namespace fluidray::detail
