// Small frames through the in-situ engine under mpirun: with Distribution::Auto a frame below
// kSmallFramePerRank particles per rank is preprocessed at rank 0 (stats "distribution":
// "root"), a larger one with halos ("halo"), an explicit Halo is kept; every image equals the
// one-process engine's image of the same particles, pixel for pixel.
#include "fluidray/generate.hpp"
#include "fluidray/insitu.hpp"
#include "fluidray/names.hpp"
#include "mpi_check.hpp"
#include "parallel/communicator.hpp"
#include "parallel/distributed.hpp"
#include "solver_split.hpp"
#include <cstdio>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

using namespace fluidray;

namespace {

using testing::expect;

struct Published {
    std::string distribution;
    std::vector<uint8_t> rgba;
};

// One frame of `frame` through an engine on `fortran_comm` (-1: no MPI); rank 0's result.
Published run(int fortran_comm, const ParticleFrame& frame, Distribution d) {
    InSituEngine engine(fortran_comm);
    Published p;
    engine.set_sink([&](const PublishedFrame& f) {
        p.distribution = nlohmann::json::parse(*f.stats_json).value("distribution", "");
        p.rgba = f.image->rgba;
    });
    EngineSettings s;
    s.view.width = 64;
    s.view.height = 48;
    s.view.color_by = "speed";
    s.distribution = d;
    engine.execute(
        [&] {
            FrameInput in;
            in.particles = frame;
            return in;
        },
        s);
    return p;
}

} // namespace

int main(int argc, char** argv) {
    MPI_Init(&argc, &argv);
    int rank = 0, size = 1;
    MPI_Comm_rank(MPI_COMM_WORLD, &rank);
    MPI_Comm_size(MPI_COMM_WORLD, &size);
    const int world = MPI_Comm_c2f(MPI_COMM_WORLD);
    DamBreakOptions opt;
    opt.h = 0.05;
    struct Case {
        std::size_t particles;
        Distribution distribution;
        const char* expected;
    };
    // 3 000: below the threshold at 2 and 3 ranks; 12 000 per rank: above it.
    const Case cases[] = {{3000, Distribution::Auto, "root"},
                          {3000, Distribution::Halo, "halo"},
                          {12000 * static_cast<std::size_t>(size), Distribution::Auto, "halo"}};
    for (const Case& c : cases) {
        const ParticleData all = generate_dam_break(c.particles, 7, opt);
        const std::vector<int> owner = testing::split_owners(all, "slabs", size, 7);
        const testing::SolverFrame local = testing::solver_frame(all, owner, rank, {});
        const Published dist = run(world, local.frame(), c.distribution);
        if (rank != 0) continue;
        // The single-process reference sees the particles in rank order, as rank 0 gathers them.
        ParticleData ordered;
        ordered.attribute_names = all.attribute_names;
        ordered.attributes.resize(all.attributes.size());
        for (int r = 0; r < size; ++r)
            for (std::size_t i : testing::owned_by(owner, r))
                testing::append(ordered, all, i, testing::position_of(all, i));
        const Published one = run(-1, ordered.frame(), Distribution::Auto);
        std::size_t differ = 0;
        for (std::size_t k = 0; k < one.rgba.size() && k < dist.rgba.size(); ++k)
            differ += one.rgba[k] != dist.rgba[k];
        std::printf("%zu particles at %d ranks, %s: distribution %s, channels differing %zu of "
                    "%zu\n",
                    all.count(), size, name_of(c.distribution), dist.distribution.c_str(), differ,
                    one.rgba.size());
        expect(dist.distribution == c.expected, std::string("distribution ") + c.expected +
                                                    " for " + std::to_string(all.count()) +
                                                    " particles");
        expect(!one.rgba.empty() && one.rgba.size() == dist.rgba.size() && differ == 0,
               "the image equals the one-process image");
    }
    return testing::finish();
}
