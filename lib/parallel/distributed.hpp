// Distribution over MPI ranks: the gather baseline (every rank gathers all owned particles and
// preprocesses the same full frame; Distribution::Gather), the small-frame path (gathered and
// preprocessed at rank 0) and the sort-first render every distribution shares (interleaved row
// bands, each rendered into an image of its own size, and the pixels gathered at rank 0). Per-rank
// preprocessing with halos, the default, is preprocess_mpi.hpp.
#pragma once
#include "communicator.hpp"
#include "fluidray/frame.hpp"
#include "fluidray/preprocess.hpp"
#include "fluidray/render.hpp"
#include <cstdint>
#include <string>
#include <vector>

namespace fluidray {

// Owned particles of every rank in rank order, with their own arrays (ghosts are dropped: every
// owned particle is present, so nobody needs them; the solver's neighbour lists are dropped
// because their indices are rank-local).
struct GatheredFrame {
    std::size_t count = 0;
    std::vector<double> position;         // 3 per particle
    std::vector<double> velocity;         // 3 per particle, or empty
    std::vector<double> smoothing_length; // 1 per particle, or empty (then constant_h)
    double constant_h = 0.0;              // length units
    std::vector<int32_t> kind;            // or empty
    std::string attribute_name;           // "" = none
    int attribute_components = 1;
    std::vector<double> attribute; // attribute_components per particle
    double gather_s = 0.0;         // wall-clock seconds of the gathers

    // Zero-copy views of the arrays above.
    ParticleFrame frame() const;
};

// Collective. Gathers the owned particles of `local` and the attribute named `attribute`
// ("" = none) from every rank, identically on every rank (root < 0) or at rank `root` only
// (the others get count and arrays of no particles). Ranks that own particles must agree on
// which arrays they pass; a rank with no particles may pass none. Throws
// Error(Stage::Parallel) on every rank when they do not.
GatheredFrame gather_frame(const ParticleFrame& local, const std::string& attribute,
                           const Communicator& comm, int root = -1);

// Frames with fewer owned particles per rank than this preprocess faster at one rank than with
// halos (Distribution::Auto then takes preprocess_at_root): measured on bench_preprocess_ghosts'
// crossover, docs/DISTRIBUTION.md "Small frames".
constexpr std::size_t kSmallFramePerRank = 10000;

// Whether Distribution::Auto preprocesses a frame of `particles` (over all ranks, > 0) at rank 0.
bool small_frame(std::size_t particles, const Communicator& comm);

// Collective. The owned particles gathered at rank 0, which preprocesses them with the threads
// of all the ranks of its node (config.threads is per rank; they wait without spinning) and
// broadcasts the model, identical on every rank (source_index: the index in the concatenation
// of all ranks' owned particles). Throws Error on every rank alike. gather_s: the particle
// gather and the model broadcast.
SurfaceModel preprocess_at_root(const ParticleFrame& local, const PreprocessConfig& config,
                                const Communicator& comm, double* gather_s = nullptr);

// The row bands rank `rank` of `size` renders: min(height, 4 * size) bands of about equal
// height, assigned round-robin so that every rank gets sky and fluid alike.
std::vector<PixelRegion> rank_regions(int width, int height, int rank, int size);

// Timings of a distributed render.
struct DistributedRenderStats {
    RenderStats render;    // summed over ranks; render_s is the slowest rank's
    double gather_s = 0.0; // wall-clock seconds of the pixel gather at rank 0
};

// Collective. Renders this rank's bands of the scene (the same on every rank) and gathers the
// pixels at rank 0, which returns the whole image (RGBA, plus depth when `depth`); other ranks
// return an empty image. Without MPI or with one rank this is render() of the whole image.
// stats is filled on rank 0.
Image render_distributed(const Scene& scene, const Camera& camera, const RenderConfig& config,
                         const Communicator& comm, DistributedRenderStats* stats = nullptr,
                         bool depth = false);

} // namespace fluidray
