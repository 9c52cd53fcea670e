// fluidray/generate.hpp — synthetic particle frames for tests, benchmarks and demos: the
// paper's benchmark scenes (Figure 2, Table 1) and plain lattice blocks, on the paper's ideal
// spacing of 0.4 h.
#pragma once
#include "fluidray/io.hpp"
#include <cstddef>
#include <cstdint>
#include <optional>
#include <string>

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

// The paper's benchmark scenes (Sponza, a static mesh scene, aside). Shapes, counts and
// thick fractions: see generate_scene.
enum class PaperScene { Sloshing, DamBreak, WaterCrossing, Droplet, DoubleDamBreak };

// "sloshing", "dambreak", "watercrossing", "droplet", "doubledambreak"; nullopt otherwise.
std::optional<PaperScene> scene_from_name(const std::string& name);
const char* scene_name(PaperScene scene);
// The paper's particle count of the scene (Table 1); Double Dam Break, which the paper
// refines from 1 M to 170 M particles, starts at 1 M.
std::size_t scene_paper_particles(PaperScene scene);

// Knobs shared by every scene; lengths in units of h.
struct SceneOptions {
    double h = 1.0;           // smoothing length h0 of the bulk, length units
    bool kinds = true;        // store Kind codes (Wall next to the tank, FreeSurface next to
                              // air, Inner otherwise); false: preprocess classifies
    double h_variation = 0.0; // relative amplitude of a smooth variation of h along x
    double jitter = 0.05;     // uniform random displacement per axis, units of the spacing
};

// One of the paper's scenes with about approx_particles particles (within a few per cent),
// in a tank with its floor at y = 0, on a jittered lattice of spacing 0.4 h. The tank and the
// bulk scale with approx_particles^(1/3); thin parts (sheets, curtains, crowns) keep their
// thickness in lattice steps. Each moment is chosen to have the paper's thick fraction
// (particles within 0.8 h of the boundary, which get anisotropic kernels) at the paper's
// count; a smaller scene has relatively more boundary. Measured at the paper's counts
// (docs/ALGORITHM.md "Test scenes"):
// - Sloshing (457 000, paper 49 % thick): a long tank at mid-swing, the surface tilted with a
//   cross wave, running up the far wall and throwing spray.
// - DamBreak (586 000, 49 %): generate_dam_break with these options.
// - WaterCrossing (2 153 000, 79 %): a shallow sheet of water over a wide floor crossed by a
//   block moving along x: a bow wave, two splash curtains thrown sideways, a wake, spray.
// - Droplet (3 765 000, 19 %): a wide pool just after a drop hit it: a crater, a crown with
//   droplets flying off its rim, and a second drop falling, with half the bulk's h (the
//   paper's FPM data has variable h; here the drop and spray are the finer resolution).
// - DoubleDamBreak (1 000 000 and up, 14 % at 170 M): two columns released from the ends of
//   a tank, their fronts met in the middle and rising in a sheet with a wavy crest that
//   sheds spray (at half the bulk's h).
// Speeds are in units of U = sqrt(g H) (g = 9.81, H the scene's height): bulk up to ~1.5 U,
// isolated spray 1–3 U, so that |v|/h of the spray is tens and stretches it visibly.
// Arrays: position, velocity, smoothing_length, kind (optional) and the attribute "speed"
// (|v|). Deterministic for a given seed.
ParticleData generate_scene(PaperScene scene, std::size_t approx_particles, uint64_t seed,
                            const SceneOptions& options = {});

// An nx x ny x nz block of particles on an exact cubic lattice with the given spacing and
// constant smoothing length h, the first particle at the origin; no kinds, zero velocity,
// attribute "speed" (all 0).
ParticleData generate_lattice_block(int nx, int ny, int nz, double spacing, double h);

} // namespace fluidray
