// fluidray/generate.hpp — synthetic particle frames for tests, benchmarks and demos: a
// dam-break-like scene and plain lattice blocks, on the paper's ideal spacing of 0.4 h.
#pragma once
#include "fluidray/io.hpp"
#include <cstddef>
#include <cstdint>

namespace fluidray {

// Knobs of generate_dam_break; lengths in units of h unless stated.
struct DamBreakOptions {
    double h = 1.0;               // smoothing length h0, length units; lattice spacing is 0.4 h0
    bool kinds = true;            // store Kind codes (wall/free surface from the lattice geometry);
                                  // false: no kind array (preprocess classifies)
    double h_variation = 0.0;     // relative amplitude of a smooth variation of h (0 = constant)
    double jitter = 0.05;         // uniform random displacement per axis, units of the spacing
    double spray_fraction = 0.01; // fraction of the particles that are spray droplets
};

// A dam break a moment after the gate opened, in a tank with its floor at y = 0 and walls at
// x = 0, z = 0 and z = depth: the remaining water column against the back wall, a sloped front
// running along the floor that thins to a few layers, and isolated spray droplets flying ahead
// of it with their own velocities. Particles sit on a jittered lattice of spacing 0.4 h.
// Every length scales with approx_particles^(1/3) (L = the scale in lattice steps). The
// proportions make about half of the particles thick at 586 000 particles (48.7 % measured
// with kinds, the paper's Dam Break has 49 %): the thick layer is ~2.7 lattice steps deep
// (0.8 h past the boundary layer), so most of the water sits in a sheet of 6–15 layers —
// column 0.2 L wide and 0.5 L tall, front 4 L long falling from 0.25 of the column height
// to 6 layers as (1 - t)^4, depth 0.4 L, 1 % spray. Smaller scenes have relatively more
// boundary. Kinds (when asked): Wall for particles next to the floor or a tank
// wall, FreeSurface next to air, Inner otherwise; droplets are FreeSurface (preprocess finds
// them isolated). Arrays: position, velocity, smoothing_length, kind (optional) and the
// attribute "speed" (|v|). Deterministic for a given seed.
ParticleData generate_dam_break(std::size_t approx_particles, uint64_t seed,
                                const DamBreakOptions& options = {});

// An nx x ny x nz block of particles on an exact cubic lattice with the given spacing and
// constant smoothing length h, the first particle at the origin; no kinds, zero velocity,
// attribute "speed" (all 0).
ParticleData generate_lattice_block(int nx, int ny, int nz, double spacing, double h);

} // namespace fluidray
