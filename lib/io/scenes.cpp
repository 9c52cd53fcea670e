// The paper's benchmark scenes as voxel recipes: each scene says, for a cell of the lattice at
// normalised coordinates (units of the length scale L, in lattice steps), whether it is
// water, air or solid, and the water's velocity there; isolated spray and finer drops come on
// top. One builder turns a recipe into particles and kinds. See fluidray/generate.hpp.
#include "fluidray/error.hpp"
#include "fluidray/generate.hpp"
#include <Eigen/Core>
#include <algorithm>
#include <cmath>
#include <functional>
#include <random>

namespace fluidray {

namespace {

using V3 = Eigen::Vector3d;
enum Cell : uint8_t { Air = 0, Water = 1, Solid = 2 };
using Uniform = std::function<double()>; // [0, 1)

// A drop on its own lattice, finer than the bulk (variable h).
struct Drop {
    V3 centre;       // units of L
    double radius;   // units of L
    double h_factor; // its h (and spacing) relative to the bulk's
    V3 velocity;     // units of U
};

struct Recipe {
    V3 box; // tank extents, units of L; outside is solid except above the top (air)
    std::function<Cell(const V3&)> cell;
    std::function<V3(const V3&)> velocity; // units of U
    double speed_height = 0.5;             // U = sqrt(g * speed_height * L * spacing)
    double spray_fraction = 0.0;           // of the asked count
    double spray_h_factor = 1.0;
    std::function<void(const Uniform&, V3& pos, V3& vel)> spray; // units of L and U
    std::vector<Drop> drops;
};

double sq(double x) {
    return x * x;
}

// --- The scenes; numbers are in units of L unless they say "steps" (lattice steps) ---

// Mid-swing in a long tank: the surface tilted up towards x = max with a cross wave, a sheet
// running up the far wall, spray falling back from its top.
Recipe sloshing(double L) {
    Recipe r;
    r.box = {2.0, 0.45, 0.6}; // the lattice's box: the top just above the water
    const double d0 = 0.066, a = 0.04, bx = r.box.x(), bz = r.box.z();
    const double sheet = 6.0 / L, sheet_top = d0 + a + 0.25;
    auto eta = [=](double X, double Z) {
        return d0 - a * std::cos(M_PI * X / bx) +
               0.25 * a * std::cos(M_PI * Z / bz) * std::sin(M_PI * X / bx);
    };
    r.cell = [=](const V3& p) {
        if (p.y() < eta(p.x(), p.z())) return Water;
        if (p.x() > bx - sheet && p.y() < sheet_top) return Water;
        return Air;
    };
    r.velocity = [=](const V3& p) {
        if (p.x() > bx - sheet && p.y() > eta(p.x(), p.z())) return V3(0.0, 1.2, 0.0);
        const double depth = std::max(1e-9, eta(p.x(), p.z()));
        return V3(0.8 * std::sin(M_PI * p.x() / bx), 0.8 * (p.x() / bx - 0.3) * p.y() / depth, 0.0);
    };
    r.speed_height = d0;
    r.spray_fraction = 0.005;
    r.spray = [=](const Uniform& u, V3& pos, V3& vel) {
        pos = {bx - 0.02 - 0.15 * u(), sheet_top + 0.02 + 0.12 * u(), 0.04 + (bz - 0.08) * u()};
        vel = {-0.3 - 0.8 * u(), 0.3 + 0.9 * u(), 0.4 * (u() - 0.5)};
    };
    return r;
}

// A block driving along +x through a shallow sheet: a bow wave in front, two curtains of
// water thrown sideways from its front corners (thin, flaring outwards as they rise), a
// depressed wake behind, spray from the curtains' tops.
Recipe watercrossing(double L) {
    Recipe r;
    r.box = {3.0, 0.4, 1.2};
    const double d = 6.0 / L, zc = 0.6, half = 0.15, x0 = 1.6, x1 = 2.0, top = 0.3;
    const double t = 4.0 / L, run = 0.6, V = 1.5;
    auto block_dist = [=](double X, double Z) { // distance to the block's footprint
        const double dx = std::max({x0 - X, 0.0, X - x1});
        const double dz = std::max(std::abs(Z - zc) - half, 0.0);
        return std::hypot(dx, dz);
    };
    auto eta = [=](double X, double Z) {
        const double e = block_dist(X, Z);
        const double front = 0.5 + 0.5 * std::tanh((X - 0.5 * (x0 + x1)) / 0.05);
        const double wake = X < x1 ? std::exp(-sq(std::abs(Z - zc) / (half + 0.1))) *
                                         std::exp(-(x0 - std::min(X, x0)) / 0.4)
                                   : 0.0;
        return d * (1.0 - 0.8 * wake) + 0.08 * front * std::exp(-e / 0.06);
    };
    auto curtain = [=](const V3& p, double& height) { // inside a curtain?
        const double u = (x1 - p.x()) / run;
        if (u < 0.0 || u > 1.0) return false;
        height = 0.22 * std::pow(std::sin(M_PI * u), 0.7);
        const double y = p.y() - d;
        if (y < 0.0 || y > height) return false;
        const double z_c = half + 0.25 * u + 0.5 * y;
        return std::abs(std::abs(p.z() - zc) - z_c) < 0.5 * t;
    };
    r.cell = [=](const V3& p) {
        if (p.x() >= x0 && p.x() <= x1 && std::abs(p.z() - zc) <= half && p.y() < top) return Solid;
        double hc;
        if (p.y() < eta(p.x(), p.z()) || curtain(p, hc)) return Water;
        return Air;
    };
    r.velocity = [=](const V3& p) {
        double hc;
        const double side = p.z() > zc ? 1.0 : -1.0;
        if (p.y() >= d && curtain(p, hc))
            return V3(0.5 * V, 0.9 * V * (1.0 - (p.y() - d) / std::max(hc, 1e-9)), side * V);
        return V3(V * std::exp(-block_dist(p.x(), p.z()) / 0.1), 0.0, 0.0);
    };
    r.speed_height = top;
    r.spray_fraction = 0.01;
    r.spray = [=](const Uniform& u, V3& pos, V3& vel) {
        const double uu = 0.15 + 0.7 * u();
        const double height = 0.22 * std::pow(std::sin(M_PI * uu), 0.7);
        const double y = height + 0.01 + 0.1 * u();
        const double side = u() < 0.5 ? -1.0 : 1.0;
        pos = {x1 - uu * run, d + y, zc + side * (half + 0.25 * uu + 0.5 * y + 0.05 * u())};
        vel = {0.5 * V, V * (0.3 + 0.8 * u()), side * V * (1.0 + 0.8 * u())};
    };
    return r;
}

// A wide pool just after a drop hit it: a crater under the impact point ringed by a thin
// crown with a fingered rim, droplets flying off the rim, a second drop falling; the drop
// and the droplets have half the pool's h.
Recipe droplet(double L) {
    Recipe r;
    r.box = {1.6, 0.6, 1.6};
    const double D = 0.18, cx = 0.8, cz = 0.8, Rc = 0.16, Rr = 0.18, t = 5.0 / L;
    auto crown_height = [](double theta) { return 0.18 * (1.0 + 0.2 * std::cos(12.0 * theta)); };
    auto crown = [=](const V3& p, double& rise) {
        const double rho = std::hypot(p.x() - cx, p.z() - cz);
        const double y = p.y() - D;
        if (y < 0.0) return false;
        rise = y / crown_height(std::atan2(p.z() - cz, p.x() - cx));
        return rise <= 1.0 && std::abs(rho - (Rr + 0.35 * y)) < 0.5 * t;
    };
    r.cell = [=](const V3& p) {
        const double rho = std::hypot(p.x() - cx, p.z() - cz);
        if (p.y() < D && sq(rho) + sq(p.y() - D - 0.04) < sq(Rc)) return Air; // the crater
        const double eta = D + 0.03 * std::exp(-std::max(0.0, rho - Rr) / 0.06);
        double rise;
        if (p.y() < eta || crown(p, rise)) return Water;
        return Air;
    };
    r.velocity = [=](const V3& p) {
        const double rho = std::max(1e-9, std::hypot(p.x() - cx, p.z() - cz));
        const V3 out((p.x() - cx) / rho, 0.0, (p.z() - cz) / rho);
        double rise;
        if (crown(p, rise)) return V3(0.8 * out + V3(0.0, 0.3 + 0.7 * rise, 0.0));
        const double near = std::exp(-std::max(0.0, std::hypot(rho, p.y() - D) - Rc) / 0.08);
        return V3(0.6 * near * out + V3(0.0, -0.2 * near, 0.0));
    };
    r.speed_height = 0.5;
    r.spray_fraction = 0.004;
    r.spray_h_factor = 0.5;
    r.spray = [=](const Uniform& u, V3& pos, V3& vel) {
        const double theta = 2.0 * M_PI * u();
        const double y = crown_height(theta) * (0.9 + 0.8 * u());
        const double rho = Rr + 0.35 * y + 0.08 * u();
        const V3 out(std::cos(theta), 0.0, std::sin(theta));
        pos = V3(cx, D + y, cz) + rho * out;
        vel = (0.8 + 0.8 * u()) * out + V3(0.0, 0.4 + 0.8 * u(), 0.0);
    };
    r.drops.push_back({V3(cx, D + 0.5, cz), 0.06, 0.5, V3(0.0, -1.5, 0.0)});
    return r;
}

// Two columns released from the ends of a tank: each slumped against its wall, their fronts
// met in the middle on a thin floor sheet and rising in a sheet with a wavy crest that sheds
// spray (at half the bulk's h).
Recipe doubledambreak(double L) {
    Recipe r;
    r.box = {4.0, 0.95, 1.0};
    const double H0 = 0.75, reach = 1.1, floor_d = 0.035, jet_h = 0.8;
    auto eta = [=](double X) {
        const double xi = std::min(X, r.box.x() - X); // distance from the nearer end wall
        const double column = xi < reach ? H0 * sq(1.0 - xi / reach) : 0.0;
        return std::max(column, floor_d);
    };
    const double mid = 0.5 * r.box.x();
    auto jet_half = [=](double Y) { return (0.06 - 0.04 * Y / jet_h) + 3.0 / L; };
    r.cell = [=](const V3& p) {
        if (p.y() < eta(p.x())) return Water;
        const double crest = jet_h * (1.0 + 0.12 * std::sin(6.0 * M_PI * p.z() / r.box.z()));
        if (p.y() < crest && std::abs(p.x() - mid) < jet_half(p.y())) return Water;
        return Air;
    };
    r.velocity = [=](const V3& p) {
        const double side = p.x() < mid ? 1.0 : -1.0;
        const double xi = std::min(p.x(), r.box.x() - p.x());
        if (std::abs(p.x() - mid) < jet_half(p.y()) && p.y() > floor_d)
            return V3(0.0, 1.6 * (0.5 + p.y() / jet_h), 0.0);
        return V3(side * (0.2 + 1.0 * std::min(1.0, xi / reach)),
                  -0.3 * p.y() / H0 * (1.0 - std::min(1.0, xi / reach)), 0.0);
    };
    r.speed_height = H0;
    r.spray_fraction = 0.005;
    r.spray_h_factor = 0.5;
    r.spray = [=](const Uniform& u, V3& pos, V3& vel) {
        const double side = u() < 0.5 ? -1.0 : 1.0;
        pos = {mid + side * 0.25 * u(), jet_h + 0.25 * u(), 0.03 + 0.94 * u()};
        vel = {side * (0.3 + 0.9 * u()), 1.0 + 1.2 * u(), 0.3 * (u() - 0.5)};
    };
    return r;
}

Recipe recipe(PaperScene s, double L) {
    switch (s) {
    case PaperScene::Sloshing:
        return sloshing(L);
    case PaperScene::WaterCrossing:
        return watercrossing(L);
    case PaperScene::Droplet:
        return droplet(L);
    case PaperScene::DoubleDamBreak:
        return doubledambreak(L);
    case PaperScene::DamBreak:
        break;
    }
    throw Error(Stage::Input, "generate_scene: no recipe for this scene");
}

// The lattice of a recipe at scale L.
struct Grid {
    int nx, ny, nz;
    std::vector<uint8_t> cells;
    Cell at(int i, int j, int k) const {
        if (j >= ny) return Air;
        if (i < 0 || j < 0 || k < 0 || i >= nx || k >= nz) return Solid;
        return static_cast<Cell>(cells[(static_cast<std::size_t>(k) * ny + j) * nx + i]);
    }
};

Grid grid(const Recipe& r, double L) {
    Grid g;
    g.nx = std::max(2, static_cast<int>(std::lround(r.box.x() * L)));
    g.ny = std::max(2, static_cast<int>(std::lround(r.box.y() * L)));
    g.nz = std::max(2, static_cast<int>(std::lround(r.box.z() * L)));
    g.cells.resize(static_cast<std::size_t>(g.nx) * g.ny * g.nz);
    std::size_t c = 0;
    for (int k = 0; k < g.nz; ++k)
        for (int j = 0; j < g.ny; ++j)
            for (int i = 0; i < g.nx; ++i)
                g.cells[c++] = r.cell(V3(i + 0.5, j + 0.5, k + 0.5) / L);
    return g;
}

// Lattice points of a drop: offsets in units of its own spacing from its centre.
int drop_steps(const Drop& d, double L) {
    return std::max(1, static_cast<int>(std::lround(d.radius * L / d.h_factor)));
}
bool in_drop(int a, int b, int c, int n) {
    return sq(a + 0.5) + sq(b + 0.5) + sq(c + 0.5) < sq(n);
}
std::size_t drop_count(const Drop& d, double L) {
    const int n = drop_steps(d, L);
    std::size_t c = 0;
    for (int a = -n; a < n; ++a)
        for (int b = -n; b < n; ++b)
            for (int e = -n; e < n; ++e)
                c += in_drop(a, b, e, n);
    return c;
}

std::size_t bulk_count(const Recipe& r, double L) {
    const Grid g = grid(r, L);
    std::size_t c = std::count(g.cells.begin(), g.cells.end(), static_cast<uint8_t>(Water));
    for (const Drop& d : r.drops)
        c += drop_count(d, L);
    return c;
}

void push3(std::vector<double>& v, const V3& p) {
    v.push_back(p.x());
    v.push_back(p.y());
    v.push_back(p.z());
}

} // namespace

std::optional<PaperScene> scene_from_name(const std::string& name) {
    for (PaperScene s : {PaperScene::Sloshing, PaperScene::DamBreak, PaperScene::WaterCrossing,
                         PaperScene::Droplet, PaperScene::DoubleDamBreak})
        if (name == scene_name(s)) return s;
    return std::nullopt;
}

const char* scene_name(PaperScene s) {
    switch (s) {
    case PaperScene::Sloshing:
        return "sloshing";
    case PaperScene::DamBreak:
        return "dambreak";
    case PaperScene::WaterCrossing:
        return "watercrossing";
    case PaperScene::Droplet:
        return "droplet";
    case PaperScene::DoubleDamBreak:
        return "doubledambreak";
    }
    return "";
}

std::size_t scene_paper_particles(PaperScene s) {
    switch (s) {
    case PaperScene::Sloshing:
        return 457000;
    case PaperScene::DamBreak:
        return 586000;
    case PaperScene::WaterCrossing:
        return 2153000;
    case PaperScene::Droplet:
        return 3765000;
    case PaperScene::DoubleDamBreak:
        return 1000000;
    }
    return 0;
}

ParticleData generate_scene(PaperScene scene, std::size_t approx_particles, uint64_t seed,
                            const SceneOptions& o) {
    if (scene == PaperScene::DamBreak) {
        DamBreakOptions d;
        d.h = o.h;
        d.kinds = o.kinds;
        d.h_variation = o.h_variation;
        d.jitter = o.jitter;
        return generate_dam_break(approx_particles, seed, d);
    }
    if (!(o.h > 0.0) || !std::isfinite(o.h))
        throw Error(Stage::Input, "SceneOptions.h must be a positive finite number");
    if (!(o.h_variation >= 0.0 && o.h_variation < 1.0))
        throw Error(Stage::Input, "SceneOptions.h_variation must be in [0, 1)");
    if (!(o.jitter >= 0.0 && o.jitter < 0.5))
        throw Error(Stage::Input, "SceneOptions.jitter must be in [0, 0.5)");
    ParticleData data;
    data.attribute_names = {"speed"};
    data.attributes.resize(1);
    if (approx_particles == 0) return data;

    // Length scale: the count grows like L^3 (the recipes' thin parts are set in lattice
    // steps, so not exactly); three corrections land within a few per cent.
    const double target_bulk =
        static_cast<double>(approx_particles) * (1.0 - recipe(scene, 100.0).spray_fraction);
    double L = std::cbrt(target_bulk / 0.5);
    for (int it = 0; it < 4; ++it) {
        const double c =
            static_cast<double>(std::max<std::size_t>(1, bulk_count(recipe(scene, L), L)));
        L *= std::cbrt(target_bulk / c);
    }
    const Recipe r = recipe(scene, L);
    const Grid g = grid(r, L);
    const double s = 0.4 * o.h;
    const double U = std::sqrt(9.81 * r.speed_height * L * s);
    const double x_len = g.nx * s;

    std::mt19937_64 rng(seed);
    const Uniform uni = [&rng]() { return static_cast<double>(rng() >> 11) * 0x1.0p-53; };
    auto jitter = [&]() { return o.jitter * (2.0 * uni() - 1.0); };
    // One draw per statement: a call's arguments are unsequenced (GCC evaluates V3(a(), b(), c())
    // right to left, clang left to right), so the seeded scene would depend on the compiler.
    // z, y, x is the order GCC used, so GCC's scenes are those of earlier versions.
    auto jitter3 = [&]() {
        const double z = jitter();
        const double y = jitter();
        const double x = jitter();
        return V3(x, y, z);
    };
    auto h_at = [&](double x, double factor) {
        return factor * o.h * (1.0 + o.h_variation * std::sin(2.0 * M_PI * x / x_len));
    };
    auto emit = [&](const V3& x, const V3& v, double h, Kind kind) {
        push3(data.position, x);
        push3(data.velocity, v);
        data.smoothing_length.push_back(h);
        if (o.kinds) data.kind.push_back(static_cast<int32_t>(kind));
    };

    // --- Bulk on the lattice: Wall next to a solid cell, FreeSurface next to air ---
    for (int k = 0; k < g.nz; ++k)
        for (int j = 0; j < g.ny; ++j)
            for (int i = 0; i < g.nx; ++i) {
                if (g.at(i, j, k) != Water) continue;
                const Cell nb[6] = {g.at(i - 1, j, k), g.at(i + 1, j, k), g.at(i, j - 1, k),
                                    g.at(i, j + 1, k), g.at(i, j, k - 1), g.at(i, j, k + 1)};
                Kind kind = Kind::Inner;
                for (Cell c : nb)
                    if (c == Solid)
                        kind = Kind::Wall;
                    else if (c == Air && kind == Kind::Inner)
                        kind = Kind::FreeSurface;
                const V3 cell(i + 0.5, j + 0.5, k + 0.5);
                const V3 x = (cell + jitter3()) * s;
                emit(x, U * r.velocity(cell / L), h_at(x.x(), 1.0), kind);
            }

    // --- Drops on their own, finer lattices ---
    for (const Drop& d : r.drops) {
        const int n = drop_steps(d, L);
        const double sd = s * d.h_factor;
        const V3 c = d.centre * L * s;
        for (int a = -n; a < n; ++a)
            for (int b = -n; b < n; ++b)
                for (int e = -n; e < n; ++e) {
                    if (!in_drop(a, b, e, n)) continue;
                    const bool surface = !in_drop(a - 1, b, e, n) || !in_drop(a + 1, b, e, n) ||
                                         !in_drop(a, b - 1, e, n) || !in_drop(a, b + 1, e, n) ||
                                         !in_drop(a, b, e - 1, n) || !in_drop(a, b, e + 1, n);
                    const V3 x =
                        c + (V3(a + 0.5, b + 0.5, e + 0.5) + jitter3()) * sd;
                    emit(x, U * d.velocity, h_at(x.x(), d.h_factor),
                         surface ? Kind::FreeSurface : Kind::Inner);
                }
    }

    // --- Spray: isolated droplets (preprocess finds them isolated) ---
    const auto n_spray = static_cast<std::size_t>(
        std::lround(static_cast<double>(approx_particles) * r.spray_fraction));
    for (std::size_t m = 0; m < n_spray; ++m) {
        V3 p, v;
        r.spray(uni, p, v);
        const V3 x = p * L * s;
        emit(x, U * v, h_at(x.x(), r.spray_h_factor), Kind::FreeSurface);
    }

    auto& speed = data.attributes[0];
    speed.resize(data.count());
    for (std::size_t i = 0; i < data.count(); ++i)
        speed[i] = std::sqrt(sq(data.velocity[3 * i]) + sq(data.velocity[3 * i + 1]) +
                             sq(data.velocity[3 * i + 2]));
    return data;
}

} // namespace fluidray
