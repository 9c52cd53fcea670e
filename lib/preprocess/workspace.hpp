// The working state that the preprocessing stages (paper §4.2) pass along, one array per
// quantity; each stage reads what earlier stages wrote and fills its own part.
#pragma once
#include "fluidray/model.hpp"
#include "fluidray/preprocess.hpp"
#include <Eigen/Core>
#include <algorithm>
#include <cstdint>
#include <limits>
#include <memory>
#include <string>
#include <utility>
#include <vector>

namespace fluidray::detail {

// Leaves new elements default-initialised (uninitialised for scalars): for a large array that
// threads fill right after it is sized, so that its pages are not zeroed by one thread first.
template <class T> struct UninitAllocator : std::allocator<T> {
    template <class U> struct rebind { using other = UninitAllocator<U>; };
    UninitAllocator() = default;
    template <class U> UninitAllocator(const UninitAllocator<U>&) noexcept {}
    template <class U> void construct(U* p) noexcept { ::new (static_cast<void*>(p)) U; }
    template <class U, class... A> void construct(U* p, A&&... a) {
        ::new (static_cast<void*>(p)) U(std::forward<A>(a)...);
    }
};

// Particles after regrouping: thick boundary first [0, n_thick), inner particles after.
// Ghosts (from other ranks) are regrouped too and flagged; only owned particles end up in
// the SurfaceModel. Positions are relative to `origin` (the frame's bounds centre) and in
// double precision so that huge coordinates keep their accuracy.
struct Workspace {
    Eigen::Vector3d origin = Eigen::Vector3d::Zero();
    double h_avg = 0.0;

    std::vector<Eigen::Vector3d> x;     // original positions
    std::vector<Eigen::Vector3d> xs;    // smoothed positions (== x for inner particles)
    std::vector<Eigen::Vector3d> v;     // velocities (zero when the frame has none)
    std::vector<double> h;              // smoothing lengths
    std::vector<int32_t> kind;          // Kind codes after classification (isolated included)
    std::vector<uint32_t> neighbours_h; // N_i: other particles within h_i (for particles the
                                        // solver calls inner, counting stops at
                                        // isolated_neighbours: only N_i < that matters)
    std::vector<uint8_t> ghost;         // 1 for ghosts
    std::vector<uint32_t> source;       // regrouped index -> index in the input frame
    std::size_t n_thick = 0;            // thick boundary particles are [0, n_thick)

    std::vector<int32_t> component; // thick: component id; inner: -1 (matches every id)

    // Neighbours cached during smoothing: for each thick particle i, the particles j != i
    // within r_s = 1.25 h_i of x_i (original positions), CSR into regrouped indices.
    std::vector<uint32_t> nb_offset; // n_thick + 1
    std::vector<uint32_t, UninitAllocator<uint32_t>> nb_index;

    // Kernels of the thick particles.
    std::vector<Eigen::Matrix3d> G;
    std::vector<uint8_t> degenerate; // 1 where the covariance was degenerate (isolated kernel)
    std::vector<double> rho;         // eq. 2

    std::size_t size() const { return x.size(); }
    bool isolated(std::size_t i) const { return kind[i] == static_cast<int32_t>(Kind::Isolated); }
};

// ks(h) = sum_k coeffs[k] * (h / h_avg)^k, fitted in §4.2 "Determine kernel scaling factors".
struct ScalingCurve {
    ScalingFit fit = ScalingFit::Lattice;
    std::vector<double> coeffs; // in powers of h / h_avg
    double h_avg = 1.0;
    // The polynomial is only trusted over the sampled range of t = h / h_avg: outside it the
    // value at the nearest end is used (defaults: no clamping).
    double t_lo = -std::numeric_limits<double>::infinity();
    double t_hi = std::numeric_limits<double>::infinity();
    std::string note; // why a fallback was taken ("" when the fit was used as is)
    double operator()(double h) const {
        const double t = std::min(std::max(h / h_avg, t_lo), t_hi);
        double r = 0.0;
        for (std::size_t k = coeffs.size(); k-- > 0;)
            r = r * t + coeffs[k];
        return r;
    }
};

// --- Stages written in kernels.cpp / scaling.cpp / density.cpp ---

// Kernels (eq. 6) use the cached neighbours within kernel_radius * h_i, and the weight of
// eq. 5 with r_s = kernel_radius * h_i too, so weights fall continuously to 0 at the cut-off
// (paper: "only consider neighbors within the search radius r_s = h_i"). Units of h_i.
constexpr double kernel_radius = 1.0;

// k_s = det(C)^(-1/3) of a full simple-cubic neighbourhood at spacing 0.4 h (the paper's
// ideal spacing) within kernel_radius * h, C in units of h: the ScalingFit::Lattice value.
double lattice_scaling();

// Samples up to config.scaling_samples inner particles (seeded), computes k_s = det(C)^(-1/3)
// of each from `inner_neighbours` (callback-free: CSR over the sampled particles, built by the
// caller from the all-particle grid within h_i), buckets over h and fits the polynomial.
// sample[i] is the regrouped index of the i-th sampled particle.
ScalingCurve fit_scaling(const Workspace& ws, const std::vector<uint32_t>& sample,
                         const std::vector<uint32_t>& sample_nb_offset,
                         const std::vector<uint32_t>& sample_nb_index,
                         const PreprocessConfig& config);

// The two halves of fit_scaling: k_s of each sampled particle (0 where its covariance is
// not full rank), and the bucketed polynomial fit of (h, k_s) pairs; h_min/h_max bound the h
// of the whole frame for the plausibility guard. Distributed preprocessing fits the pairs
// gathered from every rank.
std::vector<double> sample_scaling_factors(const Workspace& ws, const std::vector<uint32_t>& sample,
                                           const std::vector<uint32_t>& sample_nb_offset,
                                           const std::vector<uint32_t>& sample_nb_index);
ScalingCurve fit_scaling_pairs(const std::vector<double>& h, const std::vector<double>& ks,
                               double h_avg, double h_min, double h_max,
                               const PreprocessConfig& config);

// Anisotropic kernels (eq. 6–9) of all thick particles, isolated ones by eq. 10; fills
// ws.G and ws.degenerate.
void compute_kernels(Workspace& ws, const ScalingCurve& ks, const PreprocessConfig& config);

// The isolated kernel of eq. 10 for velocity v and smoothing length h.
Eigen::Matrix3d isolated_kernel(const Eigen::Vector3d& v, double h, const PreprocessConfig& config);

// Densities rho_i (eq. 2) over thick neighbours, then fills the thick part of `model`:
// centre, G, bounds (eq. 11), coeff = det(G)/rho, source_index.
void compute_density_and_model(Workspace& ws, const PreprocessConfig& config, SurfaceModel& model);

// Tight AABB of the ellipsoid {x : ||G (x - c)|| <= 1} (eq. 11).
AABB ellipsoid_bounds(const Eigen::Vector3d& c, const Eigen::Matrix3d& G);

} // namespace fluidray::detail
