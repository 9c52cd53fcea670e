// main.cpp — fluidray-mock-solver: an MPI-parallel weakly compressible SPH dam break that renders
// itself in situ through fluidray's C ABI every --every steps (command line: SPEC.md "Mock
// solver").
#include "checksum.hpp"
#include "control.hpp"
#include "coupling.hpp"
#include "decomposition.hpp"
#include "fluidray/names.hpp"
#include "neighbours.hpp"
#include "sph.hpp"

#include <CLI/CLI.hpp>
#include <mpi.h>
#ifdef _OPENMP
#include <omp.h>
#endif

#include <algorithm>
#include <chrono>
#include <cinttypes>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <string>
#include <thread>
#include <unistd.h>

using namespace fluidray::mock;

namespace {

struct Options {
    std::size_t particles = 20000;
    int steps = 200;
    int every = 20;
    int rebalance = 20; // re-balance the slabs at the first rebuild this many steps after the last
    double skin = 0.15; // neighbour-list skin, in units of the coarse h
    bool checksum = false;
    bool rss_check = false;
    double rss_margin_mb = 16.0;
    int rss_warmup = 60;       // steps before the RSS baseline is taken
    double step_delay_s = 0.0; // sleep per step (outside the timings): keeps a small run alive
    bool quiet = false;
};

// Resident set size of this process in MiB (/proc/self/statm).
double rss_mib() {
    std::ifstream f("/proc/self/statm");
    long pages_total = 0, pages_resident = 0;
    f >> pages_total >> pages_resident;
    return static_cast<double>(pages_resident) * static_cast<double>(sysconf(_SC_PAGESIZE)) /
           (1024.0 * 1024.0);
}

struct GlobalStats {
    int64_t particles = 0;
    int64_t kinds[4] = {0, 0, 0, 0};
    double max_speed = 0, rho_min = 0, rho_max = 0;
    double front = 0; // largest x of any particle: the surge front, m
    bool finite = true;
};

GlobalStats global_stats(const std::vector<Particle>& parts, std::size_t owned, MPI_Comm comm) {
    GlobalStats g;
    int64_t counts[5] = {static_cast<int64_t>(owned), 0, 0, 0, 0};
    double mx[4] = {0.0, -1e300, -1e300, 0.0}; // max speed, -rho_min, rho_max, front
    int bad = 0;
    for (std::size_t i = 0; i < owned; ++i) {
        const Particle& p = parts[i];
        ++counts[1 + std::clamp(p.kind, 0, 3)];
        mx[0] = std::max(mx[0], p.speed);
        mx[1] = std::max(mx[1], -p.rho);
        mx[2] = std::max(mx[2], p.rho);
        mx[3] = std::max(mx[3], p.x[0]);
        for (int a = 0; a < 3; ++a)
            if (!std::isfinite(p.x[a]) || !std::isfinite(p.v[a])) bad = 1;
    }
    MPI_Allreduce(MPI_IN_PLACE, counts, 5, MPI_INT64_T, MPI_SUM, comm);
    MPI_Allreduce(MPI_IN_PLACE, mx, 4, MPI_DOUBLE, MPI_MAX, comm);
    MPI_Allreduce(MPI_IN_PLACE, &bad, 1, MPI_INT, MPI_MAX, comm);
    g.particles = counts[0];
    for (int k = 0; k < 4; ++k)
        g.kinds[k] = counts[1 + k];
    g.max_speed = mx[0];
    g.rho_min = -mx[1];
    g.rho_max = mx[2];
    g.front = mx[3];
    g.finite = bad == 0;
    return g;
}

// One line, and status 2 on every rank, as fluidray-render does for a bad command line.
int usage_error(int rank, std::string message) {
    if (rank == 0) {
        std::replace(message.begin(), message.end(), '\n', ' ');
        std::fprintf(stderr, "fluidray-mock-solver: error: %s (see --help)\n", message.c_str());
    }
    return 2;
}

// The ghost layer the solver exchanges and what it tells fluidray about it.
struct GhostLayer {
    double width = 0.0;    // every particle within this of an owned one is a ghost, m
    double exchange = 0.0; // width + skin: what the exchange at a list build reaches, m
    const char* why = "";  // where the width comes from, for the log
};

// `request`: "" (the solver's own interaction reach), "auto" (as wide as fluidray asks, never
// narrower than the solver's own) or a width in units of h_vis. `reach`: the widest pair radius
// of the lists; `needed`: fluidray_ghost_width_needed (0 = unknown). Ghosts are exchanged at a
// list build and kept until a particle has moved skin / 2, so the layer a frame sees is the
// exchange width minus the skin. Sets `error` for a width the solver cannot work with.
GhostLayer ghost_layer(const std::string& request, double reach, double skin, double h_vis,
                       double needed, std::string& error) {
    GhostLayer g;
    g.width = reach;
    g.why = "the solver's interaction reach";
    if (request == "auto") {
        if (needed > reach) {
            g.width = needed;
            g.why = "as fluidray asks, --ghost-width auto";
        } else {
            g.why = needed > 0 ? "--ghost-width auto: the solver's reach is wide enough"
                               : "--ghost-width auto, fluidray unavailable: the solver's reach";
        }
    } else if (!request.empty()) {
        const double w = std::stod(request) * h_vis;
        if (w < reach) {
            char text[160];
            std::snprintf(text, sizeof text,
                          "--ghost-width %s is narrower than the solver's interaction reach, "
                          "%.4g h_vis",
                          request.c_str(), reach / h_vis);
            error = text;
        }
        g.width = w;
        g.why = "--ghost-width";
    }
    g.exchange = g.width + skin;
    return g;
}

// `thread_level`: what MPI_Init_thread provided.
int run(int argc, char** argv, MPI_Comm comm, int thread_level) {
    int rank = 0, size = 1;
    MPI_Comm_rank(comm, &rank);
    MPI_Comm_size(comm, &size);

    SphConfig sph;
    CouplingOptions vis;
    Options opt;
    std::string camera = "tank";
    bool no_neighbours = false, no_refine = false, no_tank = false, no_ghost_ids = false;
    std::string ghost_width_request, periodic;
    int threads = 0;
    CLI::App app{
        "fluidray-mock-solver: MPI weakly compressible SPH dam break rendered in situ by fluidray"};
    app.add_option("--particles", opt.particles, "approximate number of fluid particles")
        ->check(CLI::Range(std::size_t{64}, std::size_t{200000000}));
    app.add_option("--steps", opt.steps, "time steps to run")->check(CLI::Range(0, 100000000));
    app.add_option("--every", opt.every, "visualise every E steps (and step 0)")
        ->check(CLI::Range(1, 100000000));
    app.add_option("--out", vis.out_dir,
                   "folder for frame_%06d.png and stats.jsonl (none: nothing written)");
    app.add_option("--width", vis.width, "image width in pixels")->check(CLI::Range(1, 16384));
    app.add_option("--height", vis.height, "image height in pixels")->check(CLI::Range(1, 16384));
    app.add_option("--mode", vis.mode, "render mode")
        ->check(CLI::IsMember(fluidray::names_of<fluidray::RenderMode>()));
    app.add_option("--seed", sph.seed, "seed of the initial particle jitter");
    app.add_flag("--no-neighbours", no_neighbours,
                 "let fluidray search neighbours instead of passing the solver's lists");
    app.add_option("--ghost-width", ghost_width_request,
                   "ghost layer the solver exchanges, in units of h_vis (the h handed to "
                   "fluidray), or auto: as wide as fluidray asks; default: the solver's own "
                   "interaction reach")
        ->check(CLI::PositiveNumber | CLI::IsMember({"auto"}));
    app.add_option("--ghost-ids", vis.ghost_ids,
                   "how fluidray learns each ghost's owner: owner (rank and index, default), "
                   "global (every particle's global id, particle_id) or none (fluidray builds "
                   "its own halo)")
        ->check(CLI::IsMember({"owner", "global", "none"}));
    app.add_flag("--no-ghost-ids", no_ghost_ids, "the same as --ghost-ids none");
    app.add_flag("--half-lists", vis.half_lists,
                 "pass the pair list with each pair once (Newton's third law)");
    app.add_option("--periodic", periodic,
                   "periodic boundary: the fluid wraps around in z, no walls there")
        ->check(CLI::IsMember({"z"}));
    app.add_option("--threads", threads,
                   "OpenMP threads per rank (solver and fluidray); 0 = default")
        ->check(CLI::Range(0, 1024));
    app.add_flag("--checksum", opt.checksum,
                 "print the state checksum at each visualised step and abort if fluidray changed "
                 "solver memory");
    app.add_option("--color-by", vis.color_by, "colour-map an attribute")
        ->check(CLI::IsMember({"", "speed", "pressure", "density"}));
    app.add_option("--colormap", vis.colormap, "transfer function")
        ->check(CLI::IsMember(fluidray::names_of<fluidray::Colormap>()));
    app.add_option("--distribution", vis.distribution,
                   "how several ranks build the model (config.distribution): auto (fluidray's "
                   "choice), halo, gather")
        ->check(CLI::IsMember(fluidray::names_of<fluidray::Distribution>()));
    app.add_option("--camera", camera,
                   "tank: fixed view of the tank; auto: fluidray frames the fluid")
        ->check(CLI::IsMember({"tank", "auto"}));
    app.add_option("--alpha", sph.alpha, "artificial viscosity coefficient")
        ->check(CLI::Range(0.0, 10.0));
    app.add_option("--delta", sph.delta, "delta-SPH density diffusion coefficient")
        ->check(CLI::Range(0.0, 10.0));
    app.add_option("--cfl", sph.cfl, "time step in units of h_min / c0")
        ->check(CLI::Range(0.01, 1.0));
    app.add_flag("--no-tank", no_tank,
                 "no tank triangles (floor, back and left wall) in the scene");
    app.add_flag("--no-refine", no_refine, "no refined region (one spacing, one h)");
    app.add_option("--rebalance", opt.rebalance, "re-balance the slabs every M steps")
        ->check(CLI::Range(1, 100000000));
    app.add_option("--skin", opt.skin, "neighbour-list skin in units of h (0: rebuild every step)")
        ->check(CLI::Range(0.0, 2.0));
    app.add_flag("--rss-check", opt.rss_check,
                 "sample the resident set size every 20 steps and fail if it grows");
    app.add_option("--rss-margin", opt.rss_margin_mb, "allowed RSS growth after warm-up, MiB")
        ->check(CLI::Range(0.0, 1e6));
    app.add_option("--rss-warmup", opt.rss_warmup, "steps before the RSS baseline")
        ->check(CLI::Range(0, 100000000));
    app.add_option("--serve", vis.serve,
                   "rank 0 serves frames and steering here, e.g. tcp://127.0.0.1:5560 "
                   "(port * = any free one; the 'serving on' line names it)");
    std::vector<std::string> serve_keys;
    app.add_option("--serve-keys", serve_keys,
                   "CURVE for --serve: the server's secret key file and the allow-list file")
        ->expected(2)
        ->check(CLI::ExistingFile);
    app.add_flag("--async", vis.async,
                 "fluidray_execute copies the arrays and returns; frames are built meanwhile");
    app.add_option("--tolerance", vis.tolerance,
                   "config.tolerance: depth error bound in h_avg (0 = the default settings)");
    app.add_option("--step-delay", opt.step_delay_s,
                   "sleep this many seconds per step (not counted in the step timings)")
        ->check(CLI::Range(0.0, 10.0));
    app.add_flag("--quiet", opt.quiet, "only the summary lines (and solver commands)");
    try {
        app.parse(argc, argv);
    } catch (const CLI::CallForHelp& e) {
        if (rank == 0) app.exit(e);
        return 0;
    } catch (const CLI::ParseError& e) {
        return usage_error(rank, e.what());
    }
    if (!serve_keys.empty()) {
        if (vis.serve.empty()) return usage_error(rank, "--serve-keys needs --serve");
        vis.secret_key_file = serve_keys[0];
        vis.allow_list_file = serve_keys[1];
    }
    if (vis.async && thread_level < MPI_THREAD_MULTIPLE) {
        if (rank == 0)
            std::fprintf(stderr,
                         "fluidray-mock-solver: --async needs MPI_THREAD_MULTIPLE; this "
                         "MPI provides level %d only\n",
                         thread_level);
        return 1;
    }
    if (vis.half_lists && no_neighbours)
        return usage_error(rank, "--half-lists needs the lists (not --no-neighbours)");
    sph.particles = opt.particles;
    sph.refine = !no_refine;
    sph.periodic_z = periodic == "z";
    vis.periodic_z = sph.periodic_z;
    if (no_ghost_ids) vis.ghost_ids = "none";
    vis.neighbours = !no_neighbours;
    vis.camera_tank = camera == "tank";
    vis.tank_geometry = !no_tank;
    vis.threads = threads;
#ifdef _OPENMP
    if (threads > 0) omp_set_num_threads(threads);
#endif

    const SphConstants k = derive_constants(sph);
    for (int a = 0; a < 3; ++a)
        vis.box[a] = k.box[a];
    // Lists (and ghosts) reach the widest pair radius plus a skin, so they stay valid until a
    // particle has moved skin / 2; only then are slabs, ghosts and lists rebuilt.
    const double skin = opt.skin * k.h_max;
    const double h_vis = k.dx / 0.4; // the largest h handed to fluidray
    const double reach = std::max(2.0 * k.h_max, 1.25 * h_vis);
    const double cell = reach + skin;
    // Every row holds each particle within max(2 h_ij, 1.25 h_vis_i) + skin, which is at least
    // (1.25 + skin / h_vis) h_vis_i since h_vis_i <= h_vis.
    vis.list_radius_h = 1.25 + skin / h_vis;

    // Every rank builds the same lattice, the slabs are cut by count, each keeps its own.
    std::vector<Particle> parts = make_dam_break(sph, k, -1e300, 1e300);
    const std::size_t total = parts.size();
    Slabs slabs = balanced_slabs(x_histogram(parts, parts.size(), k.box[0]), k.box[0], size);
    parts.erase(std::remove_if(parts.begin(), parts.end(),
                               [&](const Particle& p) { return slabs.owner(p.x[0]) != rank; }),
                parts.end());
    parts.shrink_to_fit();
    std::size_t owned = parts.size();
    if (rank == 0) {
        std::size_t refined = 0;
        for (const Particle& p : make_dam_break(sph, k, -1e300, 1e300))
            refined += p.level == 1;
        std::printf(
            "fluidray-mock-solver: %zu particles (%zu refined) on %d rank(s), dx %.5g m, h %.5g m "
            "(h_vis %.5g m), c0 %.4g m/s, dt %.4g s, %d steps, tank %.3g x %.3g x %.3g m\n",
            total, refined, size, k.dx, k.h_max, k.dx / 0.4, k.c0, k.dt, opt.steps, k.box[0],
            k.box[1], k.box[2]);
        std::fflush(stdout);
    }

    if (rank == 0 && !vis.out_dir.empty()) {
        std::error_code ec;
        std::filesystem::create_directories(vis.out_dir, ec); // fluidray reports it if this failed
    }
    // Before the first frame, as a solver that can widen its halo would: ask fluidray how wide
    // a ghost layer it needs, choose the layer, tell fluidray.
    Coupling coupling(vis, comm);
    std::string layer_error;
    const double needed = coupling.ghost_width_needed(h_vis);
    const GhostLayer layer =
        ghost_layer(ghost_width_request, reach, skin, h_vis, needed, layer_error);
    if (!layer_error.empty()) return usage_error(rank, layer_error);
    // One image per side, and never a particle and its own image within one row's reach.
    const double period = sph.periodic_z ? k.box[2] : 0.0;
    if (period > 0.0 && (layer.exchange >= period || 2.0 * cell >= period)) {
        char text[200];
        std::snprintf(text, sizeof text,
                      "--periodic z: the tank is %.4g m deep, it must be deeper than the ghost "
                      "layer (%.4g m) and than twice the lists' reach (%.4g m)",
                      period, layer.exchange, 2.0 * cell);
        return usage_error(rank, text);
    }
    coupling.set_ghost_width(layer.width);
    if (rank == 0) {
        std::printf("fluidray-mock-solver: ghost layer %.5g m = %.4g h_vis (%s), exchanged "
                    "with skin %.4g m; fluidray_ghost_width_needed %.5g m = %.4g h_vis; %s\n",
                    layer.width, layer.width / h_vis, layer.why, skin, needed, needed / h_vis,
                    vis.ghost_ids == "owner"    ? "ghost owners passed"
                    : vis.ghost_ids == "global" ? "ghost global ids passed (particle_id)"
                                                : "no ghost owners (--ghost-ids none)");
        std::fflush(stdout);
    }
    if (!vis.serve.empty()) {
        // Serving was the point of the run: without the server (port in use, bad key file),
        // stop on every rank rather than run unwatched. fluidray printed why.
        int served = coupling.active() ? 1 : 0;
        MPI_Allreduce(MPI_IN_PLACE, &served, 1, MPI_INT, MPI_MIN, comm);
        if (!served) return 1;
        if (rank == 0) std::printf("serving on %s\n", coupling.server_endpoint().c_str());
        std::fflush(stdout);
    }
    SolverControl control(coupling, sph, rank == 0);
    NeighbourLists lists, half; // full rows; each pair once (--half-lists)
    Rates rates;
    GhostPlan plan;
    double step_time_sum = 0.0, run_step_time = 0.0;
    int steps_since_vis = 0, vis_failures = 0;
    double rss_base = -1.0, rss_peak = 0.0;
    bool rss_failed = false;
    double time = 0.0;
    std::vector<double> reference; // owned positions at the last list build
    int next_rebalance = opt.rebalance, rebuilds = 0;
    int steps_run = opt.steps;
    bool stopped = false;

    for (int n = 0;; ++n) {
        if (!control.before_step(n)) {
            steps_run = n;
            stopped = true;
            break;
        }
        const double t0 = MPI_Wtime();
        // -- decomposition: when a particle has moved skin / 2 since the last build: re-balance,
        //    migrate, sort, new ghosts and lists; otherwise only fresh values for the same ghosts
        double moved = 0.0;
        for (std::size_t i = 0; i < reference.size() / 3 && n > 0; ++i)
            for (int a = 0; a < 3; ++a)
                moved = std::max(moved, std::abs(parts[i].x[a] - reference[3 * i + a]));
        MPI_Allreduce(MPI_IN_PLACE, &moved, 1, MPI_DOUBLE, MPI_MAX, comm);
        // moved is the largest coordinate change; sqrt(3) bounds the distance from it.
        if (n == 0 || std::sqrt(3.0) * moved >= 0.5 * skin) {
            if (n >= next_rebalance) {
                slabs = rebalance(parts, owned, k.box[0], comm);
                next_rebalance = n + opt.rebalance;
            }
            wrap_periodic(k, parts, owned);
            owned = migrate(parts, owned, slabs, comm);
            sort_owned(parts, owned, cell);
            plan = exchange_ghosts(parts, owned, slabs, layer.exchange, period, comm);
            build_neighbours(parts, owned, skin, lists);
            if (vis.half_lists) half_lists(parts, owned, lists, half);
            reference.resize(3 * owned);
            for (std::size_t i = 0; i < owned; ++i)
                for (int a = 0; a < 3; ++a)
                    reference[3 * i + a] = parts[i].x[a];
            ++rebuilds;
        } else {
            refresh_ghosts(parts, owned, plan, comm);
        }
        const bool visualise = n % opt.every == 0;
        if (visualise) {
            classify(sph, k, parts, owned, lists);
            refresh_ghosts(parts, owned, plan, comm); // ghosts carry their owner's kind
        }
        double t1 = MPI_Wtime();
        double prepare = t1 - t0;

        if (visualise) {
            double mean_step = steps_since_vis > 0 ? step_time_sum / steps_since_vis : prepare;
            MPI_Allreduce(MPI_IN_PLACE, &mean_step, 1, MPI_DOUBLE, MPI_MAX, comm);
            const GlobalStats g = global_stats(parts, owned, comm);
            uint64_t state = 0, before = 0;
            const std::initializer_list<const std::vector<int32_t>*> handed = {
                &lists.offsets, &lists.indices,    &half.offsets, &half.indices,
                &plan.owner,    &plan.owner_index, &plan.periodic};
            if (opt.checksum) {
                state = state_checksum(parts, owned, comm);
                before = memory_checksum(parts, handed);
            }
            const double v0 = MPI_Wtime();
            const bool ok = coupling.visualise(n, time, mean_step, parts, owned, plan,
                                               vis.half_lists ? half : lists);
            const double vis_s = MPI_Wtime() - v0;
            if (!ok) ++vis_failures;
            if (opt.checksum) {
                const uint64_t after = memory_checksum(parts, handed);
                if (after != before) {
                    std::fprintf(stderr,
                                 "fluidray-mock-solver: rank %d: fluidray modified the solver's "
                                 "arrays at step %d (checksum %016" PRIx64 " -> %016" PRIx64 ")\n",
                                 rank, n, before, after);
                    MPI_Abort(comm, 4);
                }
            }
            int64_t pairs[2] = {static_cast<int64_t>(lists.indices.size()),
                                static_cast<int64_t>(owned)};
            MPI_Allreduce(MPI_IN_PLACE, pairs, 2, MPI_INT64_T, MPI_SUM, comm);
            if (rank == 0 && !opt.quiet) {
                std::printf(
                    "step %6d t %.5f s: front %.4g m, %.1f neighbours/particle, max speed %.4g "
                    "m/s, density %.6g..%.6g, kinds inner %" PRId64 " isolated %" PRId64
                    " wall %" PRId64 " surface %" PRId64 ", solver %.4f s/step, fluidray %.3f s\n",
                    n, time, g.front, pairs[1] ? static_cast<double>(pairs[0]) / pairs[1] : 0.0,
                    g.max_speed, g.rho_min, g.rho_max, g.kinds[0], g.kinds[1], g.kinds[2],
                    g.kinds[3], mean_step, vis_s);
            }
            if (rank == 0 && opt.checksum)
                std::printf("checksum step %d: %016" PRIx64 "\n", n, state);
            std::fflush(stdout);
            if (rank == 0 && opt.checksum && !vis.out_dir.empty()) {
                // Next to the frames, so tests can compare runs at different rank counts.
                std::ofstream f(vis.out_dir + "/checksums.txt",
                                n == 0 ? std::ios::trunc : std::ios::app);
                char line[64];
                std::snprintf(line, sizeof line, "step %d state %016" PRIx64 "\n", n, state);
                f << line;
            }
            if (!g.finite || g.particles != static_cast<int64_t>(total)) {
                if (rank == 0)
                    std::fprintf(stderr,
                                 "fluidray-mock-solver: the simulation broke down at step %d "
                                 "(%s)\n",
                                 n, g.finite ? "particles lost" : "non-finite state");
                return 5;
            }
            step_time_sum = 0.0;
            steps_since_vis = 0;
        }
        if (opt.rss_check && n % 20 == 0) {
            const double rss = rss_mib();
            if (n >= opt.rss_warmup && rss_base < 0) rss_base = rss;
            rss_peak = std::max(rss_peak, rss);
            if (rss_base >= 0 && rss > rss_base + opt.rss_margin_mb) rss_failed = true;
            if (!opt.quiet) std::printf("rss rank %d step %d: %.1f MiB\n", rank, n, rss);
        }
        if (n == opt.steps) break;

        // -- physics: rates at x_n, leapfrog to x_{n+1}
        t1 = MPI_Wtime();
        compute_rates(sph, k, parts, owned, lists, rates);
        integrate(sph, k, parts, owned, rates);
        time += k.dt;
        const double step_s = prepare + (MPI_Wtime() - t1);
        step_time_sum += step_s;
        run_step_time += step_s;
        ++steps_since_vis;
        if (opt.step_delay_s > 0)
            std::this_thread::sleep_for(std::chrono::duration<double>(opt.step_delay_s));
    }

    if (!coupling.wait()) ++vis_failures;
    double mean = steps_run > 0 ? run_step_time / steps_run : 0.0;
    MPI_Allreduce(MPI_IN_PLACE, &mean, 1, MPI_DOUBLE, MPI_MAX, comm);
    double blocked = coupling.blocked_median_s(); // the slowest rank's median
    MPI_Allreduce(MPI_IN_PLACE, &blocked, 1, MPI_DOUBLE, MPI_MAX, comm);
    const long long skipped = static_cast<long long>(coupling.frames_skipped());
    int failures = vis_failures;
    MPI_Allreduce(MPI_IN_PLACE, &failures, 1, MPI_INT, MPI_MAX, comm);
    int rss_bad = rss_failed ? 1 : 0;
    MPI_Allreduce(MPI_IN_PLACE, &rss_bad, 1, MPI_INT, MPI_MAX, comm);
    const std::string summary = coupling.summary();
    if (rank == 0) {
        std::printf("fluidray-mock-solver: done, %d steps%s, mean solver step %.4f s (slowest "
                    "rank), %d list rebuilds, %d visualisation failure(s), blocked_s median "
                    "%.4f s (slowest rank), %lld frame(s) skipped\n%s\n",
                    steps_run, stopped ? " (stopped by a client)" : "", mean, rebuilds, failures,
                    blocked, skipped, summary.c_str());
        std::fflush(stdout);
    }
    if (opt.rss_check) {
        std::printf("rss rank %d: baseline %.1f MiB, peak %.1f MiB, margin %.1f MiB: %s\n", rank,
                    rss_base, rss_peak, opt.rss_margin_mb, rss_failed ? "GREW" : "ok");
        if (rss_bad) return 3;
    }
    return 0;
}

} // namespace

int main(int argc, char** argv) {
    // --async runs fluidray's frame on a thread that calls MPI while the solver does. Requested
    // for every run, so that a synchronous and an asynchronous run differ in config.async only.
    int provided = MPI_THREAD_SINGLE;
    MPI_Init_thread(&argc, &argv, MPI_THREAD_MULTIPLE, &provided);
    int rc = 1;
    try {
        rc = run(argc, argv, MPI_COMM_WORLD, provided);
    } catch (const std::exception& e) {
        std::fprintf(stderr, "fluidray-mock-solver: %s\n", e.what());
        MPI_Abort(MPI_COMM_WORLD, 1);
    }
    MPI_Finalize();
    return rc;
}
