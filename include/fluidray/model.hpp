// fluidray/model.hpp — SurfaceModel: the anisotropic-kernel surface that preprocess() builds
// and the renderer ray traces (paper §4.1–4.2).
#pragma once
#include <Eigen/Core>
#include <cstdint>
#include <limits>
#include <string>
#include <vector>

namespace fluidray {

// Axis-aligned box, in model coordinates (relative to SurfaceModel::origin).
struct AABB {
    Eigen::Vector3f lo{Eigen::Vector3f::Constant(std::numeric_limits<float>::infinity())};
    Eigen::Vector3f hi{Eigen::Vector3f::Constant(-std::numeric_limits<float>::infinity())};
    bool empty() const { return !(lo.x() <= hi.x()); }
    void extend(const Eigen::Vector3f& p) {
        lo = lo.cwiseMin(p);
        hi = hi.cwiseMax(p);
    }
    void extend(const AABB& b) {
        lo = lo.cwiseMin(b.lo);
        hi = hi.cwiseMax(b.hi);
    }
};

// Wall-clock time of one named stage, in seconds.
struct StageTime {
    std::string name;
    double seconds = 0.0;
};

// Which path the kernel scaling fit ks(h) took (SPEC "Kernel scaling").
enum class ScalingFit : int {
    Polynomial = 0, // least-squares polynomial over the h buckets
    Constant = 1,   // one distinct h (or one bucket): the fit is a constant
    Lattice = 2,    // no inner particles: the value a full lattice neighbourhood gives
};
const char* scaling_fit_name(ScalingFit f) noexcept;

// What preprocessing did, per stage.
struct PreprocessStats {
    std::size_t particles = 0;          // owned particles of the frame
    std::size_t thick_particles = 0;    // particles in the thick boundary
    std::size_t inner_particles = 0;    // the rest, rendered as inner spheres
    std::size_t boundary_particles = 0; // free surface + wall + isolated
    std::size_t isolated_particles = 0; // N_i < isolated_neighbours
    std::size_t components = 0;         // connected components of the thick boundary
    std::size_t degenerate_kernels = 0; // covariance degenerate: given the isolated kernel
    bool kinds_from_solver = false;     // false: classified from the neighbourhood
    bool neighbours_from_solver = false;
    ScalingFit scaling_fit = ScalingFit::Lattice;
    std::vector<double> scaling_coeffs; // ks(h) = sum c_k h^k (h in units of h_avg)
    std::vector<StageTime> stage_s;     // one entry per stage, in order
    double total_s = 0.0;
};

// The preprocessed surface. Thick-boundary arrays are indexed alike (size thick_count());
// inner arrays alike (size inner_count()). Coordinates are relative to `origin` so that
// frames far from the world origin keep float precision.
struct SurfaceModel {
    Eigen::Vector3d origin = Eigen::Vector3d::Zero(); // world = origin + model coordinates
    float h_avg = 0.0f;                               // mean h of all particles of the frame
    float iso = 0.2f;                                 // iso value of phi

    // Thick boundary: smoothed centre, G (3x3), tight AABB (eq. 11),
    // coefficient det(G)/rho (eq. 1–2), index of the particle in the input frame.
    // G maps an offset r to kernel space: W(r) = det(G) P(||G r||).
    std::vector<Eigen::Vector3f> centre;
    std::vector<Eigen::Matrix3f> G;
    std::vector<AABB> bounds;
    std::vector<float> coeff;
    std::vector<uint32_t> source_index;
    // Colour-mapped attribute per thick particle; empty when nothing is colour mapped.
    std::string attribute_name;
    std::vector<float> attribute;

    // Inner particles: sphere centre (original position) and radius (0.5 h).
    std::vector<Eigen::Vector3f> inner_centre;
    std::vector<float> inner_radius;

    PreprocessStats stats;

    std::size_t thick_count() const { return centre.size(); }
    std::size_t inner_count() const { return inner_centre.size(); }
    // Bounds of all kernels and spheres, in model coordinates.
    AABB bounds_all() const;
};

// Scalar field phi at model-space point x (eq. 1), by brute force over all kernels.
// For tests and tools; the renderer has its own accelerated path.
double field_brute_force(const SurfaceModel& m, const Eigen::Vector3d& x);

// P(x) = 1 - (6x^5 - 15x^4 + 10x^3) on [0,1], 0 beyond (reversed smootherstep).
inline double kernel_profile(double x) {
    if (x >= 1.0) return 0.0;
    if (x <= 0.0) return 1.0;
    const double x3 = x * x * x;
    return 1.0 - x3 * (x * (6.0 * x - 15.0) + 10.0);
}
// dP/dx.
inline double kernel_profile_derivative(double x) {
    if (x >= 1.0 || x <= 0.0) return 0.0;
    const double x2 = x * x;
    return -30.0 * x2 * (x - 1.0) * (x - 1.0);
}

} // namespace fluidray
