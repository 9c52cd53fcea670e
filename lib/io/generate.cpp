// Synthetic frames: the dam-break scene (a height field on a jittered lattice plus spray) and
// lattice blocks. See fluidray/generate.hpp for the geometry and its tuning.
#include "fluidray/generate.hpp"
#include "fluidray/error.hpp"
#include <algorithm>
#include <cmath>
#include <random>

namespace fluidray {

namespace {

// Proportions of the scene in units of the length scale L (lattice steps); tuned so that the
// thick boundary holds about half of the particles at 586 000 particles.
constexpr double kColumnWidth = 0.20;  // column extent along x
constexpr double kColumnHeight = 0.50; // column height
constexpr double kFrontLength = 4.0;   // sloped front along x
constexpr double kFrontHeight = 0.25;  // front height where it leaves the column, of the column's
constexpr int kFrontMinLayers = 6;     // thinnest front, layers
constexpr double kDepth = 0.40;        // tank depth along z
constexpr double kFrontPower = 4.0;    // front height profile (1 - t)^p

struct Layout {
    int cx = 0, cy = 0, fx = 0, nz = 0;
    std::vector<int> height; // layers of water at each x column
    std::size_t count() const {
        std::size_t s = 0;
        for (int hgt : height)
            s += static_cast<std::size_t>(hgt);
        return s * static_cast<std::size_t>(nz);
    }
};

Layout layout(double L) {
    Layout l;
    l.cx = std::max(2, static_cast<int>(std::lround(kColumnWidth * L)));
    l.cy = std::max(2, static_cast<int>(std::lround(kColumnHeight * L)));
    l.fx = std::max(1, static_cast<int>(std::lround(kFrontLength * L)));
    l.nz = std::max(2, static_cast<int>(std::lround(kDepth * L)));
    const int top = std::max(kFrontMinLayers, static_cast<int>(std::lround(kFrontHeight * l.cy)));
    l.height.assign(static_cast<std::size_t>(l.cx + l.fx), l.cy);
    for (int i = 0; i < l.fx; ++i) {
        const double t = static_cast<double>(i) / l.fx;
        const double hgt =
            kFrontMinLayers + (top - kFrontMinLayers) * std::pow(1.0 - t, kFrontPower);
        l.height[static_cast<std::size_t>(l.cx + i)] =
            std::max(1, static_cast<int>(std::lround(hgt)));
    }
    return l;
}

void push3(std::vector<double>& v, double a, double b, double c) {
    v.push_back(a);
    v.push_back(b);
    v.push_back(c);
}

} // namespace

ParticleData generate_dam_break(std::size_t approx_particles, uint64_t seed,
                                const DamBreakOptions& o) {
    if (!(o.h > 0.0) || !std::isfinite(o.h))
        throw Error(Stage::Input, "DamBreakOptions.h must be a positive finite number");
    if (!(o.h_variation >= 0.0 && o.h_variation < 1.0))
        throw Error(Stage::Input, "DamBreakOptions.h_variation must be in [0, 1)");
    if (!(o.jitter >= 0.0 && o.jitter < 0.5))
        throw Error(Stage::Input, "DamBreakOptions.jitter must be in [0, 0.5)");
    if (!(o.spray_fraction >= 0.0 && o.spray_fraction < 1.0))
        throw Error(Stage::Input, "DamBreakOptions.spray_fraction must be in [0, 1)");
    ParticleData d;
    d.attribute_names = {"speed"};
    d.attributes.resize(1);
    if (approx_particles == 0) return d;

    // Length scale: the bulk count grows like L^3; two corrections land close to the target.
    const double target_bulk = static_cast<double>(approx_particles) * (1.0 - o.spray_fraction);
    double L = std::cbrt(target_bulk / 0.2);
    for (int it = 0; it < 3; ++it) {
        const double c = static_cast<double>(std::max<std::size_t>(1, layout(L).count()));
        L *= std::cbrt(target_bulk / c);
    }
    const Layout l = layout(L);
    const std::size_t n_bulk = l.count();
    const auto n_spray = static_cast<std::size_t>(
        std::lround(static_cast<double>(approx_particles) * o.spray_fraction));
    const std::size_t n = n_bulk + n_spray;
    const double s = 0.4 * o.h;
    const int nx = l.cx + l.fx;
    const double x_len = nx * s;
    // Speed scale: the front runs at about sqrt(g H) for a column of H = cy * s with g = 9.81.
    const double U = std::sqrt(9.81 * l.cy * s);

    d.position.reserve(3 * n);
    d.velocity.reserve(3 * n);
    d.smoothing_length.reserve(n);
    if (o.kinds) d.kind.reserve(n);
    std::mt19937_64 rng(seed);
    auto uni = [&rng]() { return static_cast<double>(rng() >> 11) * 0x1.0p-53; }; // [0, 1)
    auto h_at = [&](double x) {
        return o.h * (1.0 + o.h_variation * std::sin(2.0 * M_PI * x / x_len));
    };

    // --- Bulk: column and front on the jittered lattice ---
    for (int i = 0; i < nx; ++i) {
        const int H = l.height[static_cast<std::size_t>(i)];
        const int Hl = i > 0 ? l.height[static_cast<std::size_t>(i - 1)] : H;
        const int Hr = i + 1 < nx ? l.height[static_cast<std::size_t>(i + 1)] : 0;
        const double t_front = i < l.cx ? 0.0 : static_cast<double>(i - l.cx) / l.fx;
        for (int j = 0; j < H; ++j)
            for (int k = 0; k < l.nz; ++k) {
                const double x = (i + 0.5 + o.jitter * (2.0 * uni() - 1.0)) * s;
                const double y = (j + 0.5 + o.jitter * (2.0 * uni() - 1.0)) * s;
                const double z = (k + 0.5 + o.jitter * (2.0 * uni() - 1.0)) * s;
                push3(d.position, x, y, z);
                // Column: draining towards the front; front: accelerating along the floor.
                double vx, vy;
                if (i < l.cx) {
                    const double a = static_cast<double>(i) / l.cx;
                    vx = 0.5 * U * a * a;
                    vy = -0.3 * U * a * static_cast<double>(j) / l.cy;
                } else {
                    vx = U * (0.6 + 0.8 * t_front);
                    vy = -0.05 * U * (1.0 - t_front);
                }
                push3(d.velocity, vx, vy, 0.0);
                d.smoothing_length.push_back(h_at(x));
                if (o.kinds) {
                    const bool wall = j == 0 || i == 0 || k == 0 || k == l.nz - 1;
                    const bool air = j == H - 1 || j >= Hl || j >= Hr;
                    d.kind.push_back(static_cast<int32_t>(wall  ? Kind::Wall
                                                          : air ? Kind::FreeSurface
                                                                : Kind::Inner));
                }
            }
    }

    // --- Spray: droplets above and ahead of the front, flying forward and up ---
    for (std::size_t m = 0; m < n_spray; ++m) {
        const double xi = l.cx + 0.2 * l.fx + (0.8 * l.fx + 0.2 * L) * uni();
        const int col = static_cast<int>(xi);
        const double ground = col < nx ? l.height[static_cast<std::size_t>(col)] : 0.0;
        const double lo = ground + 4.0, hi = std::max(lo, 0.9 * l.cy);
        const double x = xi * s, y = (lo + (hi - lo) * uni()) * s;
        const double z = (2.0 + (l.nz - 4.0) * uni()) * s;
        push3(d.position, x, y, z);
        // One draw per statement: a call's arguments are unsequenced (GCC drew these three
        // right to left, clang left to right: another frame per compiler). z, y, x is GCC's
        // order, so the frames generated before stay the same.
        const double vz = U * 0.3 * (uni() - 0.5);
        const double vy = U * (0.8 * uni() - 0.2);
        const double vx = U * (1.2 + 0.6 * uni());
        push3(d.velocity, vx, vy, vz);
        d.smoothing_length.push_back(h_at(x));
        if (o.kinds) d.kind.push_back(static_cast<int32_t>(Kind::FreeSurface));
    }

    auto& speed = d.attributes[0];
    speed.resize(d.count());
    for (std::size_t i = 0; i < d.count(); ++i)
        speed[i] = std::sqrt(d.velocity[3 * i] * d.velocity[3 * i] +
                             d.velocity[3 * i + 1] * d.velocity[3 * i + 1] +
                             d.velocity[3 * i + 2] * d.velocity[3 * i + 2]);
    return d;
}

ParticleData generate_lattice_block(int nx, int ny, int nz, double spacing, double h) {
    if (nx < 0 || ny < 0 || nz < 0)
        throw Error(Stage::Input, "generate_lattice_block: negative lattice size");
    if (!(spacing > 0.0) || !(h > 0.0))
        throw Error(Stage::Input, "generate_lattice_block: spacing and h must be positive");
    ParticleData d;
    const std::size_t n = static_cast<std::size_t>(nx) * ny * nz;
    d.position.reserve(3 * n);
    for (int k = 0; k < nz; ++k)
        for (int j = 0; j < ny; ++j)
            for (int i = 0; i < nx; ++i)
                push3(d.position, i * spacing, j * spacing, k * spacing);
    d.velocity.assign(3 * n, 0.0);
    d.smoothing_length.assign(n, h);
    d.attribute_names = {"speed"};
    d.attributes = {std::vector<double>(n, 0.0)};
    return d;
}

} // namespace fluidray
