// sph.cpp — weakly compressible SPH for the mock solver's dam break: setup, rates, leapfrog, kinds.
#include "sph.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

namespace fluidray::mock {
namespace {

constexpr double kPi = 3.14159265358979323846;

uint64_t splitmix64(uint64_t x) {
    x += 0x9e3779b97f4a7c15ull;
    x = (x ^ (x >> 30)) * 0xbf58476d1ce4e5b9ull;
    x = (x ^ (x >> 27)) * 0x94d049bb133111ebull;
    return x ^ (x >> 31);
}

// Uniform in [-1, 1), a function of (seed, id, component) only.
double jitter_value(uint64_t seed, int64_t id, int c) {
    const uint64_t r = splitmix64(splitmix64(seed) ^ splitmix64(static_cast<uint64_t>(id) * 3 + c));
    return static_cast<double>(r >> 11) * (2.0 / 9007199254740992.0) - 1.0;
}

// The mirror images of a particle across the tank walls near particle i: for each walled axis
// at most one wall is within reach, so there are up to 7 images (faces, edges, corner). A
// periodic axis has no walls: its neighbours across the boundary are the ghosts' periodic
// images, in the lists like any particle.
struct Mirrors {
    int count = 0;
    int axes[7] = {0}; // bit mask of mirrored axes
    double wall[3] = {0, 0, 0};
};

Mirrors mirrors_near(const SphConstants& k, const double* x, double reach) {
    int active = 0;
    Mirrors m;
    for (int a = 0; a < 3; ++a) {
        if (k.periodic[a]) continue;
        if (x[a] < reach) {
            active |= 1 << a;
            m.wall[a] = 0.0;
        } else if (k.box[a] - x[a] < reach) {
            active |= 1 << a;
            m.wall[a] = k.box[a];
        }
    }
    for (int mask = 1; mask < 8; ++mask)
        if ((mask & active) == mask) m.axes[m.count++] = mask;
    return m;
}

// Position and velocity of a particle's image across the walls of `mask` (free slip: the
// normal velocity flips, the tangential one is kept).
void mirror(const Mirrors& m, int mask, const Particle& p, double* x, double* v) {
    for (int a = 0; a < 3; ++a) {
        if (mask & (1 << a)) {
            x[a] = 2.0 * m.wall[a] - p.x[a];
            v[a] = -p.v[a];
        } else {
            x[a] = p.x[a];
            v[a] = p.v[a];
        }
    }
}

} // namespace

double pressure(const SphConstants& k, const SphConfig& config, double rho) {
    return k.B * (std::pow(rho / config.rho0, config.gamma) - 1.0);
}

SphConstants derive_constants(const SphConfig& c) {
    SphConstants k;
    const double volume = c.column_width * c.column_height * c.depth;
    const double refined = c.refine ? (1.0 - c.refine_x) * (1.0 - c.refine_y) : 0.0;
    const double n = static_cast<double>(std::max<std::size_t>(c.particles, 64));
    double dx = std::cbrt(volume * (1.0 + 7.0 * refined) / n);
    k.cells[0] = std::max(2, static_cast<int>(std::lround(c.column_width / dx)));
    dx = c.column_width / k.cells[0];
    k.cells[1] = std::max(2, static_cast<int>(std::lround(c.column_height / dx)));
    k.cells[2] = std::max(2, static_cast<int>(std::lround(c.depth / dx)));
    k.dx = dx;
    k.h_max = c.h_over_dx * dx;
    k.h_min = c.refine ? 0.5 * k.h_max : k.h_max;
    const double height = k.cells[1] * dx;
    k.c0 = c.sound_speed_factor * std::sqrt(2.0 * c.gravity * height);
    k.B = k.c0 * k.c0 * c.rho0 / c.gamma;
    k.dt = std::min(c.cfl * k.h_min / k.c0, 0.25 * std::sqrt(k.h_min / c.gravity));
    k.box[0] = std::max(c.tank_length, c.column_width);
    k.box[1] = std::max(c.tank_height, height);
    k.box[2] = k.cells[2] * dx;
    k.periodic[2] = c.periodic_z; // the lattice is cell-centred: spacing dx across the boundary
    return k;
}

std::vector<Particle> make_dam_break(const SphConfig& c, const SphConstants& k, double x_lo,
                                     double x_hi) {
    std::vector<Particle> out;
    const double height = k.cells[1] * k.dx;
    const int rx = static_cast<int>(std::lround(c.refine_x * k.cells[0]));
    const int ry = static_cast<int>(std::lround(c.refine_y * k.cells[1]));
    int64_t id = 0;
    auto add = [&](double x, double y, double z, double spacing, int level) {
        Particle p{};
        const double xyz[3] = {x, y, z};
        for (int a = 0; a < 3; ++a)
            p.x[a] = xyz[a] + c.jitter * spacing * jitter_value(c.seed, id, a);
        p.id = id++;
        if (p.x[0] < x_lo || p.x[0] >= x_hi) return;
        // Hydrostatic start, so the column does not ring when released.
        const double ph = c.rho0 * c.gravity * (height - p.x[1]);
        p.rho = c.rho0 * std::pow(1.0 + ph / k.B, 1.0 / c.gamma);
        p.p = pressure(k, c, p.rho);
        p.h = c.h_over_dx * spacing;
        p.h_vis = spacing / 0.4;
        p.mass = c.rho0 * spacing * spacing * spacing;
        p.level = level;
        out.push_back(p);
    };
    // Cell-major order: a refined cell holds 2x2x2 particles at half spacing and half h.
    for (int i = 0; i < k.cells[0]; ++i)
        for (int j = 0; j < k.cells[1]; ++j)
            for (int l = 0; l < k.cells[2]; ++l) {
                const double x0 = i * k.dx, y0 = j * k.dx, z0 = l * k.dx;
                if (c.refine && i >= rx && j >= ry) {
                    for (int s = 0; s < 8; ++s)
                        add(x0 + (0.25 + 0.5 * (s & 1)) * k.dx,
                            y0 + (0.25 + 0.5 * ((s >> 1) & 1)) * k.dx,
                            z0 + (0.25 + 0.5 * ((s >> 2) & 1)) * k.dx, 0.5 * k.dx, 1);
                } else {
                    add(x0 + 0.5 * k.dx, y0 + 0.5 * k.dx, z0 + 0.5 * k.dx, k.dx, 0);
                }
            }
    return out;
}

void compute_rates(const SphConfig& c, const SphConstants& k, const std::vector<Particle>& parts,
                   std::size_t owned, const NeighbourLists& nl, Rates& rates) {
    rates.accel.assign(3 * owned, 0.0);
    rates.drho.assign(owned, 0.0);
    const double hydro = c.rho0 * c.gravity / (k.c0 * k.c0); // d(rho)/dy of the hydrostatic state
    // Per-particle quotients, once instead of once per pair: p / rho^2 and the volume m / rho.
    std::vector<double>& pr = rates.scratch_pr;
    std::vector<double>& vol = rates.scratch_vol;
    pr.resize(parts.size());
    vol.resize(parts.size());
#pragma omp parallel for schedule(static)
    for (std::ptrdiff_t j = 0; j < static_cast<std::ptrdiff_t>(parts.size()); ++j) {
        const Particle& p = parts[static_cast<std::size_t>(j)];
        pr[static_cast<std::size_t>(j)] = p.p / (p.rho * p.rho);
        vol[static_cast<std::size_t>(j)] = p.mass / p.rho;
    }
    const double wendland = 21.0 / (16.0 * kPi);
#pragma omp parallel for schedule(dynamic, 256)
    for (std::ptrdiff_t ii = 0; ii < static_cast<std::ptrdiff_t>(owned); ++ii) {
        const std::size_t i = static_cast<std::size_t>(ii);
        const Particle& pi = parts[i];
        const double pr_i = pr[i];
        const double reach = pi.h + k.h_max; // the widest pair support 2 h_ij of particle i
        double acc[3] = {0, 0, 0};
        double drho = 0;
        // One pair term: continuity, delta-SPH diffusion (minus its hydrostatic part),
        // pressure and artificial viscosity, with the symmetric h_ij = (h_i + h_j) / 2.
        auto pair = [&](const double* xj, const double* vj, const Particle& pj, std::size_t j) {
            const double r[3] = {pi.x[0] - xj[0], pi.x[1] - xj[1], pi.x[2] - xj[2]};
            const double r2 = r[0] * r[0] + r[1] * r[1] + r[2] * r[2];
            const double hij = 0.5 * (pi.h + pj.h);
            if (r2 >= 4.0 * hij * hij || r2 == 0.0) return;
            const double inv_h = 1.0 / hij;
            const double q = std::sqrt(r2) * inv_h;
            const double t = 1.0 - 0.5 * q;
            const double inv_h2 = inv_h * inv_h;
            const double f =
                -5.0 * wendland * inv_h2 * inv_h2 * inv_h * t * t * t; // grad W = f * r
            const double vij[3] = {pi.v[0] - vj[0], pi.v[1] - vj[1], pi.v[2] - vj[2]};
            const double vr = vij[0] * r[0] + vij[1] * r[1] + vij[2] * r[2];
            const double inv_r2 = 1.0 / (r2 + 0.01 * hij * hij);
            drho += pj.mass * vr * f;
            const double drho_dyn = (pj.rho - pi.rho) - hydro * (pi.x[1] - xj[1]);
            drho += c.delta * hij * k.c0 * 2.0 * drho_dyn * (-f * r2) * inv_r2 * vol[j];
            double pi_visc = 0.0;
            if (vr < 0.0) {
                const double mu = hij * vr * inv_r2;
                pi_visc = -2.0 * c.alpha * k.c0 * mu / (pi.rho + pj.rho);
            }
            const double s = -pj.mass * (pr_i + pr[j] + pi_visc) * f;
            acc[0] += s * r[0];
            acc[1] += s * r[1];
            acc[2] += s * r[2];
        };
        const Mirrors m = mirrors_near(k, pi.x, reach);
        double xm[3], vm[3];
        for (int s = 0; s < m.count; ++s) {
            mirror(m, m.axes[s], pi, xm, vm);
            pair(xm, vm, pi, i);
        }
        for (int32_t e = nl.offsets[i]; e < nl.offsets[i + 1]; ++e) {
            const std::size_t j = static_cast<std::size_t>(nl.indices[static_cast<std::size_t>(e)]);
            const Particle& pj = parts[j];
            pair(pj.x, pj.v, pj, j);
            for (int s = 0; s < m.count; ++s) {
                mirror(m, m.axes[s], pj, xm, vm);
                pair(xm, vm, pj, j);
            }
        }
        rates.accel[3 * i + 0] = acc[0];
        rates.accel[3 * i + 1] = acc[1] - c.gravity;
        rates.accel[3 * i + 2] = acc[2];
        rates.drho[i] = drho;
    }
}

void integrate(const SphConfig& c, const SphConstants& k, std::vector<Particle>& parts,
               std::size_t owned, const Rates& rates) {
#pragma omp parallel for schedule(static)
    for (std::ptrdiff_t ii = 0; ii < static_cast<std::ptrdiff_t>(owned); ++ii) {
        const std::size_t i = static_cast<std::size_t>(ii);
        Particle& p = parts[i];
        for (int a = 0; a < 3; ++a) {
            p.v[a] += k.dt * rates.accel[3 * i + a];
            p.x[a] += k.dt * p.v[a];
            if (k.periodic[a]) continue;
            // The mirror walls keep particles inside; this only catches the rare one that a
            // violent impact pushes through, so every image argument above stays valid.
            if (p.x[a] < 0.0) {
                p.x[a] = std::min(-p.x[a], k.box[a]);
                p.v[a] = -p.v[a];
            } else if (p.x[a] > k.box[a]) {
                p.x[a] = std::max(2.0 * k.box[a] - p.x[a], 0.0);
                p.v[a] = -p.v[a];
            }
        }
        p.rho = std::max(p.rho + k.dt * rates.drho[i], 0.5 * c.rho0);
        p.p = pressure(k, c, p.rho);
        p.speed = std::sqrt(p.v[0] * p.v[0] + p.v[1] * p.v[1] + p.v[2] * p.v[2]);
    }
}

void wrap_periodic(const SphConstants& k, std::vector<Particle>& parts, std::size_t owned) {
    for (int a = 0; a < 3; ++a) {
        if (!k.periodic[a]) continue;
        for (std::size_t i = 0; i < owned; ++i) {
            double& x = parts[i].x[a];
            if (x < 0.0)
                x += k.box[a];
            else if (x >= k.box[a])
                x -= k.box[a];
        }
    }
}

void classify(const SphConfig& c, const SphConstants& k, std::vector<Particle>& parts,
              std::size_t owned, const NeighbourLists& nl) {
#pragma omp parallel for schedule(dynamic, 256)
    for (std::ptrdiff_t ii = 0; ii < static_cast<std::ptrdiff_t>(owned); ++ii) {
        const std::size_t i = static_cast<std::size_t>(ii);
        Particle& pi = parts[i];
        // The test radius is fluidray's 1.25 h_vis, which the lists always cover.
        const double reach = 1.25 * pi.h_vis;
        const double spacing = 0.4 * pi.h_vis;
        // A periodic face counts as a wall here: fluidray leaves the periodic images out, so
        // the face is closed (docs/ABI.md) and the fluid there is its surface, drawn as at a
        // wall, the same at every rank count.
        double wall_d = std::numeric_limits<double>::infinity();
        for (int a = 0; a < 3; ++a)
            wall_d = std::min({wall_d, pi.x[a], k.box[a] - pi.x[a]});
        const double support2 = reach * reach;
        const double hv2 = pi.h_vis * pi.h_vis;
        int near = 0;
        double volume = 0.0;
        double com[3] = {0, 0, 0};
        // Volume-weighted, so the denser refined region does not pull the centre of mass.
        auto take = [&](const double* xj, const Particle& pj) {
            const double d[3] = {xj[0] - pi.x[0], xj[1] - pi.x[1], xj[2] - pi.x[2]};
            const double r2 = d[0] * d[0] + d[1] * d[1] + d[2] * d[2];
            if (r2 >= support2 || r2 == 0.0) return;
            const double vol = pj.mass / pj.rho;
            volume += vol;
            for (int a = 0; a < 3; ++a)
                com[a] += vol * d[a];
        };
        const Mirrors m = mirrors_near(k, pi.x, reach);
        double xm[3], vm[3];
        for (int s = 0; s < m.count; ++s) {
            mirror(m, m.axes[s], pi, xm, vm);
            take(xm, pi);
        }
        for (int32_t e = nl.offsets[i]; e < nl.offsets[i + 1]; ++e) {
            const Particle& pj = parts[static_cast<std::size_t>(nl.indices[e])];
            const double d[3] = {pj.x[0] - pi.x[0], pj.x[1] - pi.x[1], pj.x[2] - pi.x[2]};
            if (d[0] * d[0] + d[1] * d[1] + d[2] * d[2] <= hv2) ++near;
            take(pj.x, pj);
            for (int s = 0; s < m.count; ++s) {
                mirror(m, m.axes[s], pj, xm, vm);
                take(xm, pj);
            }
        }
        const double offset =
            volume > 0 ? std::sqrt(com[0] * com[0] + com[1] * com[1] + com[2] * com[2]) / volume
                       : std::numeric_limits<double>::infinity();
        if (wall_d < c.wall_distance * spacing)
            pi.kind = 2;
        else if (near < c.isolated_neighbours)
            pi.kind = 1;
        else if (offset > c.surface_offset * reach)
            pi.kind = 3;
        else
            pi.kind = 0;
    }
}

} // namespace fluidray::mock
