// fluidray-generate: one of the paper's scenes (or a lattice block) as a synthetic frame
// written as binary VTK, the input of the demo and of offline benchmarks.
#include "fluidray/error.hpp"
#include "fluidray/generate.hpp"
#include "vtk_writer.hpp"
#include <CLI/CLI.hpp>
#include <cstdio>

int main(int argc, char** argv) {
    CLI::App app{"fluidray-generate: write a synthetic particle frame as binary legacy VTK"};
    std::size_t particles = 200000;
    bool paper_count = false;
    uint64_t seed = 1;
    std::string out = "dambreak.vtk";
    std::string scene = "dambreak";
    fluidray::SceneOptions opt;
    bool no_kinds = false;
    app.add_option("--particles", particles, "approximate particle count")
        ->check(CLI::Range(1, 200000000));
    app.add_flag("--paper-count", paper_count,
                 "the paper's count of the scene (Table 1; doubledambreak 1000000)")
        ->excludes("--particles");
    app.add_option("--seed", seed, "random seed");
    app.add_option("--out", out, "output .vtk file");
    app.add_option("--scene", scene,
                   "sloshing, dambreak, watercrossing, droplet, doubledambreak or lattice")
        ->check(CLI::IsMember(
            {"sloshing", "dambreak", "watercrossing", "droplet", "doubledambreak", "lattice"}));
    app.add_option("--h", opt.h, "smoothing length (lattice spacing is 0.4 h)")
        ->check(CLI::PositiveNumber);
    app.add_option("--h-variation", opt.h_variation, "relative smooth variation of h")
        ->check(CLI::Range(0.0, 0.9));
    app.add_flag("--no-kinds", no_kinds, "write no kind array (fluidray classifies)");
    CLI11_PARSE(app, argc, argv);
    opt.kinds = !no_kinds;
    try {
        fluidray::ParticleData data;
        if (scene == "lattice") {
            int n = 1;
            while (static_cast<std::size_t>(n + 1) * (n + 1) * (n + 1) <= particles)
                ++n;
            data = fluidray::generate_lattice_block(n, n, n, 0.4 * opt.h, opt.h);
        } else {
            const fluidray::PaperScene s = *fluidray::scene_from_name(scene);
            if (paper_count) particles = fluidray::scene_paper_particles(s);
            data = fluidray::generate_scene(s, particles, seed, opt);
        }
        fluidray::write_vtk_binary(out, data);
        std::printf("fluidray-generate: %zu particles -> %s\n", data.count(), out.c_str());
    } catch (const std::exception& e) {
        std::fprintf(stderr, "fluidray-generate: error: %s\n", e.what());
        return 1;
    }
    return 0;
}
