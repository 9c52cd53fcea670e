// peers_vdb.cpp — OpenVDB's particles-to-level-set (Zhu & Bridson's union of spheres, what VFX
// users pick) as a mesh producer for bench_peers: one frame, one pipeline, one voxel size per
// invocation (so the peak RSS is this run's), mesh.bin + json in the contract of
// bench/peers/make_meshes.py.
//   p2ls      rasterizeSpheres at radius_scale x the particle radius (default 2, the particle
//             spacing: above sqrt 3 a lattice's interior voids close), volumeToMesh at 0;
//   p2ls_dse  the same, then the usual LevelSetFilter pass: dilate by one particle radius,
//             Gaussian smoothing over about one radius, erode by the same radius. The raster's
//             interior stays active wherever a voxel is within a sphere's inner band (nearly the
//             whole fluid when the spheres overlap), which makes the filters' renormalisation
//             cost the fluid's volume (240 s on the SPlisHSPlasH frame at 1/4): the narrow band
//             is rebuilt (levelSetRebuild) first.
#include "bench_common.hpp"
#include "fluidray/io.hpp"
#include <CLI/CLI.hpp>
#include <openvdb/openvdb.h>
#include <openvdb/tools/LevelSetFilter.h>
#include <openvdb/tools/LevelSetRebuild.h>
#include <openvdb/tools/ParticlesToLevelSet.h>
#include <openvdb/tools/VolumeToMesh.h>
#include <sys/resource.h>
#include <tbb/global_control.h>

namespace {

// The particle positions as ParticlesToLevelSet reads them; one radius for all.
struct Particles {
    using PosType = openvdb::Vec3R;
    const std::vector<double>* xyz;
    double radius;
    size_t size() const { return xyz->size() / 3; }
    void getPos(size_t n, openvdb::Vec3R& p) const {
        p = openvdb::Vec3R((*xyz)[3 * n], (*xyz)[3 * n + 1], (*xyz)[3 * n + 2]);
    }
    void getPosRad(size_t n, openvdb::Vec3R& p, openvdb::Real& r) const {
        getPos(n, p);
        r = radius;
    }
    void getPosRadVel(size_t n, openvdb::Vec3R& p, openvdb::Real& r, openvdb::Vec3R& v) const {
        getPosRad(n, p, r);
        v = openvdb::Vec3R(0.0);
    }
};

std::size_t rss_bytes() {
    std::ifstream f("/proc/self/statm");
    std::size_t pages = 0, resident = 0;
    f >> pages >> resident;
    return resident * std::size_t(sysconf(_SC_PAGESIZE));
}

std::size_t peak_rss_bytes() {
    rusage u{};
    getrusage(RUSAGE_SELF, &u);
    return std::size_t(u.ru_maxrss) * 1024;
}

// FRMESH1: magic, uint64 vertex and triangle counts, float32 xyz, uint32 indices (little endian,
// as this machine is); VDB's quads are split into two triangles each.
void write_mesh(const std::string& path, const std::vector<openvdb::Vec3s>& v,
                const std::vector<uint32_t>& tri) {
    std::ofstream f(path, std::ios::binary);
    const uint64_t counts[2] = {v.size(), tri.size() / 3};
    f.write("FRMESH1\n", 8);
    f.write(reinterpret_cast<const char*>(counts), sizeof counts);
    f.write(reinterpret_cast<const char*>(v.data()), std::streamsize(v.size() * sizeof v[0]));
    f.write(reinterpret_cast<const char*>(tri.data()), std::streamsize(tri.size() * 4));
    if (!f) throw std::runtime_error("cannot write " + path);
}

int run(int argc, char** argv) {
    CLI::App app{"bench_peers_vdb: OpenVDB particles-to-level-set mesh of one frame"};
    std::string in, frame, pipeline = "p2ls", out = "build-peers/peers_meshes";
    double radius = 0, radius_scale = 2.0, spacing_rel = 0.25;
    int threads = 2;
    app.add_option("--in", in, "particle file (.vtk, .ply, .csv)")->required();
    app.add_option("--frame", frame, "frame name in the output file names")->required();
    app.add_option("--pipeline", pipeline)->check(CLI::IsMember({"p2ls", "p2ls_dse"}));
    app.add_option("--radius", radius, "particle radius (default 0.2 x the mean h of the file)");
    app.add_option("--radius-scale", radius_scale,
                   "sphere radius / particle radius")
        ->check(CLI::PositiveNumber);
    app.add_option("--spacing-rel", spacing_rel, "voxel size / particle spacing (2 radii)")
        ->check(CLI::PositiveNumber);
    app.add_option("--threads", threads, "TBB threads")->check(CLI::Range(1, 256));
    app.add_option("--out", out, "output folder");
    CLI11_PARSE(app, argc, argv);
    tbb::global_control tbb_threads(tbb::global_control::max_allowed_parallelism, threads);
    openvdb::initialize();

    const std::vector<double> load = bench::load_average();
    const std::size_t rss0 = rss_bytes();
    const double w0 = bench::wall_s(), c0 = bench::process_cpu_s();
    const fluidray::ParticleData data = fluidray::read_particles(in);
    if (radius <= 0) {
        if (data.smoothing_length.empty())
            throw std::runtime_error("no --radius and no smoothing length in " + in);
        double sum = 0;
        for (double h : data.smoothing_length)
            sum += h;
        radius = 0.2 * sum / double(data.smoothing_length.size());
    }
    const double w_read = bench::wall_s();

    // Rasterise: a narrow band of 3 voxels (OpenVDB's default) around the union of spheres.
    // Rmin 0 keeps spheres smaller than a voxel (the coarse settings), which OpenVDB would
    // otherwise drop below 1.5 voxels.
    const double voxel = spacing_rel * 2.0 * radius, sphere = radius_scale * radius;
    openvdb::FloatGrid::Ptr grid =
        openvdb::FloatGrid::create(float(openvdb::LEVEL_SET_HALF_WIDTH * voxel));
    grid->setTransform(openvdb::math::Transform::createLinearTransform(voxel));
    grid->setGridClass(openvdb::GRID_LEVEL_SET);
    openvdb::tools::ParticlesToLevelSet<openvdb::FloatGrid> raster(*grid);
    raster.setRmin(0.0);
    raster.rasterizeSpheres(Particles{&data.position, sphere}, sphere);
    raster.finalize(true);
    const double w_raster = bench::wall_s();

    nlohmann::json setting = {{"particle_radius", radius},
                              {"sphere_radius", sphere},
                              {"radius_scale", radius_scale},
                              {"voxel_size", voxel},
                              {"half_width_voxels", openvdb::LEVEL_SET_HALF_WIDTH},
                              {"threads", threads}};
    double w_rebuild = w_raster;
    if (pipeline == "p2ls_dse") {
        const int width = std::max(1, int(std::lround(radius / voxel)));
        grid = openvdb::tools::levelSetRebuild(*grid, 0.0f, float(openvdb::LEVEL_SET_HALF_WIDTH));
        w_rebuild = bench::wall_s();
        openvdb::tools::LevelSetFilter<openvdb::FloatGrid> filter(*grid);
        filter.offset(float(-radius));
        filter.gaussian(width);
        filter.offset(float(radius));
        setting["dilate_erode"] = radius;
        setting["gaussian_width_voxels"] = width;
    }
    const double w_filter = bench::wall_s();

    std::vector<openvdb::Vec3s> points;
    std::vector<openvdb::Vec3I> tris;
    std::vector<openvdb::Vec4I> quads;
    openvdb::tools::volumeToMesh(*grid, points, tris, quads, 0.0, 0.0);
    std::vector<uint32_t> index;
    index.reserve(3 * (tris.size() + 2 * quads.size()));
    for (const openvdb::Vec3I& t : tris)
        index.insert(index.end(), {t[0], t[1], t[2]});
    for (const openvdb::Vec4I& q : quads)
        index.insert(index.end(), {q[0], q[1], q[2], q[0], q[2], q[3]});
    const double w_mesh = bench::wall_s(), cpu = bench::process_cpu_s() - c0;
    const std::size_t peak = peak_rss_bytes();

    char name[64];
    std::snprintf(name, sizeof name, "s%g", spacing_rel);
    const std::string stem = out + "/" + frame + "__" + pipeline + "__" + name;
    std::filesystem::create_directories(out);
    write_mesh(stem + ".mesh.bin", points, index);
    const nlohmann::json j = {
        {"frame", frame},
        {"pipeline", pipeline},
        {"setting", setting},
        {"spacing_rel", spacing_rel},
        {"particles", data.count()},
        {"time_s", w_mesh - w0},
        {"cpu_s", cpu},
        {"peak_rss_bytes", peak > rss0 ? peak - rss0 : 0},
        {"stages",
         {{"read_s", w_read - w0},
          {"rasterize_s", w_raster - w_read},
          {"rebuild_s", w_rebuild - w_raster},
          {"filter_s", w_filter - w_rebuild},
          {"mesh_s", w_mesh - w_filter}}},
        {"triangles", index.size() / 3},
        {"vertices", points.size()},
        {"active_voxels", grid->activeVoxelCount()},
        {"ignored_particles", raster.getMinCount() + raster.getMaxCount()},
        {"machine",
         {{"nproc", sysconf(_SC_NPROCESSORS_ONLN)}, {"load", load},
          {"load_end", bench::load_average()}}}};
    std::ofstream(stem + ".json") << j.dump(2) << "\n";
    std::cout << j.dump() << "\n";
    return 0;
}

} // namespace

int main(int argc, char** argv) { return bench::guarded("bench_peers_vdb", [&] { return run(argc, argv); }); }
