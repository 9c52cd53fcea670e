// Distributed preprocessing with the solver's ghosts against fluidray's own halo (issue 9). Run
// under mpirun at K ranks: a dam break split as a solver holds it (slabs along x, or runs of a
// space-filling curve), and, timed interleaved, preprocessing (the slowest rank's wall time) and
// the bytes all ranks sent for it with (a) fluidray's own halo, (b) the solver's ghosts at
// 2 h_max topped up with the missing shell, (c) ghosts as wide as fluidray needs (3 h_max), (b)
// and (c) also with the solver's full neighbour lists, the gather baseline and the small-frame
// path (preprocess_at_root); at one rank the whole frame with and without lists. --sizes adds
// the small-frame crossover (own halo, wide ghosts, root, gather at each size). Each run's figures
// are merged into the JSON file under its split and rank count.
#include "../tests/parallel/solver_split.hpp"
#include "bench_common.hpp"
#include "fluidray/generate.hpp"
#include "fluidray/preprocess.hpp"
#include "parallel/communicator.hpp"
#include "parallel/distributed.hpp"
#include "parallel/preprocess_mpi.hpp"
#include <CLI/CLI.hpp>
#include <fstream>
#include <map>

namespace {

using namespace fluidray;

struct Variant {
    std::string name;
    std::function<SurfaceModel(DistributedPreprocessStats&)> run;
};

// One timed run on every rank: the slowest rank's wall time, CPU seconds summed over ranks.
bench::Sample timed_everywhere(const Communicator& comm, const Variant& v,
                               DistributedPreprocessStats& ds) {
    if (comm.mpi) MPI_Barrier(comm.comm);
    const bench::Sample s = bench::timed([&] { v.run(ds); });
    bench::Sample all = s;
    if (comm.mpi) {
        MPI_Allreduce(&s.wall, &all.wall, 1, MPI_DOUBLE, MPI_MAX, comm.comm);
        MPI_Allreduce(&s.cpu, &all.cpu, 1, MPI_DOUBLE, MPI_SUM, comm.comm);
    }
    return all;
}

// The variants of one frame size at this rank count.
std::vector<Variant> variants(const ParticleData& all, const std::string& split,
                              const Communicator& comm, const PreprocessConfig& cfg,
                              bool with_lists, bool crossover,
                              std::vector<std::unique_ptr<testing::SolverFrame>>& keep) {
    std::vector<Variant> v;
    if (!comm.parallel()) {
        keep.push_back(std::make_unique<testing::SolverFrame>());
        testing::SolverOptions plain;
        *keep.back() = testing::solver_frame(all, std::vector<int>(all.count(), 0), 0, plain);
        const testing::SolverFrame* whole = keep.back().get();
        v.push_back({"single", [whole, cfg](DistributedPreprocessStats&) {
                         return preprocess(whole->frame(), cfg);
                     }});
        if (with_lists) {
            testing::SolverOptions lists;
            lists.lists = testing::Lists::Full;
            keep.push_back(std::make_unique<testing::SolverFrame>(
                testing::solver_frame(all, std::vector<int>(all.count(), 0), 0, lists)));
            const testing::SolverFrame* listed = keep.back().get();
            v.push_back({"single_lists", [listed, cfg](DistributedPreprocessStats&) {
                             return preprocess(listed->frame(), cfg);
                         }});
        }
        return v;
    }
    double h_max = 0.0;
    for (double h : all.smoothing_length)
        h_max = std::max(h_max, h);
    const std::vector<int> owner = testing::split_owners(all, split, comm.size, 1);
    auto frame_with = [&](double reach, testing::Lists lists) {
        testing::SolverOptions o;
        o.ghost_reach = o.ghost_width = reach * h_max;
        o.lists = lists;
        keep.push_back(std::make_unique<testing::SolverFrame>(
            testing::solver_frame(all, owner, comm.rank, o)));
        return keep.back().get();
    };
    const Communicator* c = &comm;
    auto distributed = [c, cfg](const testing::SolverFrame* f, HaloSource source) {
        return [c, cfg, f, source](DistributedPreprocessStats& ds) {
            return preprocess_distributed(f->frame(), cfg, *c, &ds, source);
        };
    };
    const testing::SolverFrame* thin = crossover ? nullptr : frame_with(2.0, testing::Lists::None);
    const testing::SolverFrame* wide = frame_with(kHaloWidth, testing::Lists::None);
    v.push_back({"own_halo", distributed(wide, HaloSource::Own)});
    if (!crossover) v.push_back({"ghosts_2h", distributed(thin, HaloSource::SolverGhosts)});
    v.push_back({"ghosts_wide", distributed(wide, HaloSource::SolverGhosts)});
    if (with_lists && !crossover) {
        const testing::SolverFrame* thin_l = frame_with(2.0, testing::Lists::Full);
        const testing::SolverFrame* wide_l = frame_with(kHaloWidth, testing::Lists::Full);
        v.push_back({"ghosts_2h_lists", distributed(thin_l, HaloSource::SolverGhosts)});
        v.push_back({"ghosts_wide_lists", distributed(wide_l, HaloSource::SolverGhosts)});
    }
    v.push_back({"root", [c, cfg, wide](DistributedPreprocessStats&) {
                     return preprocess_at_root(wide->frame(), cfg, *c);
                 }});
    v.push_back({"gather", [c, cfg, wide](DistributedPreprocessStats&) {
                     const GatheredFrame g = gather_frame(wide->frame(), cfg.attribute, *c);
                     return preprocess(g.frame(), cfg);
                 }});
    return v;
}

// Times the variants interleaved; figures of each on rank 0.
nlohmann::json measure(const std::vector<Variant>& v, const Communicator& comm, int repeat) {
    std::vector<DistributedPreprocessStats> stats(v.size());
    std::vector<std::function<bench::Sample()>> calls;
    for (std::size_t k = 0; k < v.size(); ++k)
        calls.push_back([&, k] { return timed_everywhere(comm, v[k], stats[k]); });
    for (auto& c : calls)
        c(); // warm-up: page faults, allocator, thread pool
    const std::vector<bench::Series> series = bench::interleaved(repeat, calls);
    nlohmann::json out;
    for (std::size_t k = 0; k < v.size(); ++k) {
        const DistributedPreprocessStats& ds = stats[k];
        unsigned long long halo = ds.halo_particles, halo_max = halo;
        if (comm.mpi)
            MPI_Allreduce(&halo, &halo_max, 1, MPI_UNSIGNED_LONG_LONG, MPI_MAX, comm.comm);
        int rows = ds.solver_rows, rows_all = rows;
        if (comm.mpi) MPI_Allreduce(&rows, &rows_all, 1, MPI_INT, MPI_MIN, comm.comm);
        out[v[k].name] = {{"wall_s", series[k].best_wall()}, {"cpu_s", series[k].best_cpu()},
                          {"runs", series[k].runs_json()},   {"particle_bytes", ds.particle_bytes},
                          {"index_bytes", ds.index_bytes},   {"refresh_bytes", ds.refresh_bytes},
                          {"halo_particles_max", halo_max},  {"solver_rows", rows_all != 0}};
    }
    return out;
}

int run(int argc, char** argv) {
    bench::Session session;
    CLI::App app{"bench_preprocess_ghosts: distributed preprocessing, own halo vs solver ghosts"};
    std::size_t particles = 500000;
    int repeat = 3;
    bool lists = true;
    std::vector<std::size_t> sizes;
    std::string split = "slabs";
    std::string out = bench::results_path("preprocess_ghosts.json");
    app.add_option("--particles", particles, "approximate particle count of the main frame");
    app.add_option("--repeat", repeat, "timed runs of each variant (best is reported)")
        ->check(CLI::Range(1, 100));
    app.add_flag("!--no-lists", lists, "skip the variants with neighbour lists");
    app.add_option("--sizes", sizes, "frame sizes of the small-frame crossover")->delimiter(',');
    app.add_option("--split", split, "how the solver splits the frame: slabs (along x), curve")
        ->check(CLI::IsMember({"slabs", "curve"}));
    app.add_option("--out", out, "JSON file to merge into ('' = print only)");
    CLI11_PARSE(app, argc, argv);

    Communicator comm = Communicator::from_fortran(MPI_Comm_c2f(MPI_COMM_WORLD));
    PreprocessConfig cfg;
    cfg.attribute = "speed";
    cfg.threads = comm.threads(0); // the engine's default: the node's cores shared by its ranks
    cfg.validated = true;          // the engine validates once per frame, before this
    DamBreakOptions opt;
    opt.h_variation = 0.3;

    nlohmann::json k;
    {
        const ParticleData all = generate_dam_break(particles, 1, opt);
        std::vector<std::unique_ptr<testing::SolverFrame>> keep;
        const auto v = variants(all, split, comm, cfg, lists, false, keep);
        k["particles"] = all.count();
        k["variants"] = measure(v, comm, repeat);
    }
    for (std::size_t n : sizes) {
        const ParticleData all = generate_dam_break(n, 1, opt);
        std::vector<std::unique_ptr<testing::SolverFrame>> keep;
        const auto v = variants(all, split, comm, cfg, false, true, keep);
        nlohmann::json m = measure(v, comm, repeat);
        m["particles"] = all.count();
        k["crossover"].push_back(m);
    }
    if (comm.rank != 0) return 0;
    k["threads_per_rank"] = cfg.threads;
    k["machine"] = session.machine();
    const auto& var = k["variants"];
    auto wall = [&](const char* name) {
        return var.contains(name) ? var[name]["wall_s"].get<double>() : 0.0;
    };
    if (comm.parallel())
        k["ratios"] = {
            {"own_halo_over_ghosts_wide", bench::ratio(wall("own_halo"), wall("ghosts_wide"))},
            {"own_halo_over_ghosts_2h", bench::ratio(wall("own_halo"), wall("ghosts_2h"))},
            {"own_halo_over_ghosts_wide_lists",
             bench::ratio(wall("own_halo"), wall("ghosts_wide_lists"))},
            {"own_halo_over_gather", bench::ratio(wall("own_halo"), wall("gather"))}};

    nlohmann::json j;
    if (!out.empty()) {
        std::ifstream f(out);
        if (f) j = nlohmann::json::parse(f, nullptr, false);
        if (j.is_discarded() || !j.is_object()) j = nlohmann::json::object();
    }
    j["benchmark"] = "preprocess_ghosts";
    j["note"] = "wall_s: the slowest rank's preprocessing, best of the interleaved runs; bytes: "
                "payload all ranks sent (particles and ghost indices building the halo, refreshes "
                "of halo copies after the stages); a dam break with h varying by 30 %, slabs "
                "along x, mpirun --oversubscribe on the machine below";
    k["split"] = split;
    j[split][std::to_string(comm.size)] = k;
    j["machine"] = k["machine"]; // of the latest run, for the report's machine table
    return bench::emit(j, out) ? 0 : 1;
}

} // namespace

int main(int argc, char** argv) {
    MPI_Init(&argc, &argv);
    int rc = bench::guarded("bench_preprocess_ghosts", [&] { return run(argc, argv); });
    MPI_Finalize();
    return rc;
}
