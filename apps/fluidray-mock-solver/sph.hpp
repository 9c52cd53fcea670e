// sph.hpp — the mock solver's physics: weakly compressible SPH (Tait EOS, Wendland C2 kernel,
// continuity density with delta-SPH diffusion, artificial viscosity, mirror walls) on a dam break.
#pragma once
#include <cstddef>
#include <cstdint>
#include <vector>

namespace fluidray::mock {

// One particle as the solver stores it: an array of structs, so the views handed to fluidray
// have a real stride (sizeof(Particle)) and point straight into the solver's memory.
struct Particle {
    double x[3];   // position, m
    double v[3];   // velocity, m/s (leapfrog: the half step before x)
    double rho;    // density, kg/m^3
    double p;      // pressure (Tait), Pa
    double h;      // SPH smoothing length, m; kernel support 2h
    double h_vis;  // smoothing length handed to fluidray, m: particle spacing / 0.4
    double mass;   // kg
    double speed;  // |v|, m/s (colour-mapping attribute)
    int64_t id;    // global particle id, stable over the run; fixes the summation order
    int32_t kind;  // fluidray kind: 0 inner, 1 isolated, 2 wall, 3 free surface
    int32_t level; // refinement level: 0 coarse, 1 refined (half spacing, half h)
};

// Physical and numerical parameters of the dam break.
struct SphConfig {
    std::size_t particles = 20000; // approximate number of fluid particles (coarse + refined)
    double column_width = 0.5;     // dam column extent along x, m; default 0.5
    double column_height = 1.0;    // dam column height (y is up), m; default 1.0
    double depth = 0.5;            // tank and column depth along z, m; default 0.5
    double tank_length = 2.0;      // tank extent along x, m; default 2.0 (4 column widths)
    double tank_height = 1.5;      // tank ceiling, m; default 1.5
    bool refine = true;            // refine the upper front corner of the column (half spacing)
    bool periodic_z = false;       // the tank's depth wraps around: no walls at z = 0 and depth
    double refine_x = 0.75;        // refined block starts at this fraction of column_width; 0.75
    double refine_y = 0.5;         // ... and at this fraction of column_height; default 0.5
    double h_over_dx = 1.6; // SPH h in units of the local spacing; default 1.6 (support 3.2 dx)
    double rho0 = 1000.0;   // rest density, kg/m^3; default 1000
    double gravity = 9.81;  // m/s^2, along -y; default 9.81
    double sound_speed_factor = 10.0; // c0 = factor * sqrt(2 g H); default 10 (Mach <= 0.1)
    double gamma = 7.0;               // Tait exponent; default 7
    double alpha = 0.2;   // artificial viscosity coefficient; default 0.2 (0.05 lets the
                          // refined block go unstable within ~400 steps)
    double delta = 0.1;   // delta-SPH density diffusion coefficient; default 0.1
    double cfl = 0.2;     // dt = cfl * h_min / c0 (and <= 0.25 sqrt(h_min/g)); default 0.2
    double jitter = 0.01; // initial random offset, in units of the local spacing; 0.01
    uint64_t seed = 1;    // seeds the jitter (per particle id, rank independent)
    // Kind classification.
    double wall_distance = 1.0; // wall kind within this many local spacings of a wall; 1.0
    double surface_offset =
        0.2; // free surface when |centre of mass offset| > this * 1.25 h_vis; 0.2
    int isolated_neighbours = 20; // isolated when fewer neighbours within h_vis; default 20
};

// Values derived from the config once (identical on every rank).
struct SphConstants {
    double dx = 0;             // coarse spacing, m
    double h_max = 0;          // largest smoothing length, m
    double h_min = 0;          // smallest smoothing length, m
    double c0 = 0;             // numerical sound speed, m/s
    double B = 0;              // Tait pressure constant, Pa
    double dt = 0;             // fixed time step, s
    double box[3] = {0, 0, 0}; // tank extent (the walls are the planes 0 and box[a]), m
    bool periodic[3] = {false, false, false}; // axis a wraps around with period box[a], no walls
    int cells[3] = {0, 0, 0};                 // coarse lattice cells of the column
    std::size_t total = 0;                    // number of particles of the whole run
};

SphConstants derive_constants(const SphConfig& config);

// The particles of the initial dam break whose x lies in [x_lo, x_hi) — every rank generates
// the same lattice and keeps its slab, so ids and positions do not depend on the rank count.
std::vector<Particle> make_dam_break(const SphConfig& config, const SphConstants& k, double x_lo,
                                     double x_hi);

// CSR neighbour lists over the owned particles; indices into owned + ghosts, each row sorted
// by global id so that every sum below runs in an order independent of the decomposition.
struct NeighbourLists {
    std::vector<int32_t> offsets; // owned + 1
    std::vector<int32_t> indices;
};

// Time derivatives of the owned particles.
struct Rates {
    std::vector<double> accel;                   // 3 per owned particle, m/s^2
    std::vector<double> drho;                    // per owned particle, kg/m^3/s
    std::vector<double> scratch_pr, scratch_vol; // p / rho^2 and m / rho of owned + ghosts
};

// Accelerations and density rates of the first `owned` particles of `parts` (owned + ghosts).
void compute_rates(const SphConfig& config, const SphConstants& k,
                   const std::vector<Particle>& parts, std::size_t owned, const NeighbourLists& nl,
                   Rates& rates);

// Leapfrog: v += dt a, x += dt v, rho += dt drho, then the EOS; clamps into the tank along the
// walled axes. Along a periodic axis a particle may leave [0, box) until the next list build
// wraps it (wrap_periodic): its list row and the ghosts' images are valid until then.
void integrate(const SphConfig& config, const SphConstants& k, std::vector<Particle>& parts,
               std::size_t owned, const Rates& rates);

// Moves the owned particles that left [0, box) along a periodic axis back by one period; only
// at a list build, before migration and the ghost exchange.
void wrap_periodic(const SphConstants& k, std::vector<Particle>& parts, std::size_t owned);

// Kinds of the owned particles: wall (near a tank wall or a periodic face), isolated (few
// neighbours within h_vis), free surface (centre-of-mass offset, with the walls' mirror images
// and the periodic images counted), inner.
void classify(const SphConfig& config, const SphConstants& k, std::vector<Particle>& parts,
              std::size_t owned, const NeighbourLists& nl);

// Tait equation of state.
double pressure(const SphConstants& k, const SphConfig& config, double rho);

} // namespace fluidray::mock
