// fluidray/preprocess.hpp — ParticleFrame -> SurfaceModel (paper §4.2). Every constant of
// the method lives in PreprocessConfig with the paper's defaults.
#pragma once
#include "fluidray/frame.hpp"
#include "fluidray/model.hpp"
#include <cstdint>
#include <string>

namespace fluidray {

// Symmetric 3x3 eigen solver used for the covariance (eq. 8).
enum class EigenSolver : int {
    Iterative = 0, // Eigen::SelfAdjointEigenSolver::compute (Jacobi/QR): accurate
    Direct = 1,    // computeDirect (closed form): faster, loses accuracy near degeneracy
};

// All constants of the preprocessing; lengths are in units of the particle's own h_i
// unless stated otherwise.
struct PreprocessConfig {
    double iso = 0.2;             // iso value of phi (§4.1)
    double r_boundary = 0.8;      // thick boundary radius r_b, units of h_i (inclusive)
    double r_component = 0.45;    // connection distance r_cc, units of max(h_i, h_j)
    double r_smooth = 1.25;       // smoothing search radius r_s, units of h_i
    double lambda = 0.9;          // smoothing strength (eq. 4)
    double lambda_isolated = 0.1; // smoothing strength when N_i < isolated_neighbours
    int isolated_neighbours = 20; // N_i below this is "isolated"
    double k_r = 4.0;             // max ratio of largest to smallest ellipsoid axis
    double v_max = 50.0;          // max normalised speed |v|/h (isolated stretch)
    double stretch = 0.3;         // d, max degree of deformation of isolated particles
    double k_n = 0.35;            // size factor of isolated kernels
    double inner_radius = 0.5;    // inner sphere radius s, units of h_i
    // Neighbourhood fallback when the solver gives no kinds: a particle is free surface
    // when the centre of mass of its neighbours within h lies farther than this from it.
    double com_offset = 0.1;    // units of h_i
    int scaling_samples = 2000; // inner particles sampled for ks(h)
    int scaling_buckets = 20;   // buckets over h
    int scaling_degree = 4;     // max degree of the ks(h) polynomial
    uint64_t seed = 1;          // for the scaling sample
    EigenSolver eigen_solver = EigenSolver::Iterative;
    int threads = 0;                   // OpenMP threads, 0 = default
    std::string attribute;             // attribute to carry for colour mapping ("" = none)
    bool use_solver_neighbours = true; // use frame.neighbour_* when present
    // Distributed runs: every rank must use the same h_avg and origin so that the per-rank
    // models combine into the single-rank one. Defaults compute them from the frame.
    double h_avg = 0.0;        // length units; 0 = mean h of the frame's owned particles
    bool fixed_origin = false; // false = origin at the centre of the owned particles' bounds
    Eigen::Vector3d origin = Eigen::Vector3d::Zero(); // world coordinates, when fixed_origin
    // The caller has run validate() on the frame already (the in-situ engine checks once,
    // agreed over all ranks); preprocess then skips its own check.
    bool validated = false;
};

// Runs every stage of §4.2 on the owned particles of `frame` (ghosts are used as neighbours,
// but not ghosts marked periodic: the periodic face is closed, docs/ABI.md). Throws
// fluidray::Error naming the stage on bad input.
SurfaceModel preprocess(const ParticleFrame& frame, const PreprocessConfig& config = {});

// Replaces the colour-mapped attribute of `model` with `name` from `frame` (the frame the
// model was built from) without preprocessing again. "" removes it.
void attach_attribute(SurfaceModel& model, const ParticleFrame& frame, const std::string& name);

} // namespace fluidray
