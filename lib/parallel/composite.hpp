// Sort-last compositing (issue 20, docs/DISTRIBUTION.md "Compositing"): every rank holds a
// full-size image of the fragments it traced in its own domain, and the ranks combine them per
// pixel over row tiles (each rank composites 1/K of the image: a reduce-scatter for the nearest
// fragment, in which MPI moves about one image per rank in log K rounds; an all-to-all of the
// contributing fragments for "over"), then rank `root` gathers the tiles.
// Not yet wired into the engine: the per-rank scenes and the clipped rays come first.
#pragma once
#include "communicator.hpp"
#include "fluidray/render.hpp"
#include <cstdint>
#include <vector>

namespace fluidray::detail {

// What one composite moved, per rank (the payload handed to MPI; MPI's own algorithm decides
// the rounds, so the reduce-scatter's figure is the nominal one of recursive halving).
struct CompositeStats {
    uint64_t reduce_bytes = 0; // sent in the reduce-scatter: (K - 1) / K of one packed image,
                               // or the fragments sent to other ranks' tiles (composite_over)
    uint64_t gather_bytes = 0; // sent in the gather of tiles: this rank's tile
    double composite_s = 0.0;
};

// Opaque and shadows: the nearest fragment wins. A pixel's key is its depth's bits (depth >= 0,
// +inf where this rank hit nothing; non-negative floats order as their bits do) above its RGBA,
// so MPI_MIN on the 64-bit keys is the whole operation: commutative, associative, exact, and a
// tie at equal depth goes to the smaller colour on every rank count. `local` must have rgba and
// depth of width x height. Collective; at `root` returns the composited image (rgba, depth),
// elsewhere an empty one.
Image composite_nearest(const Image& local, const Communicator& comm, int root,
                        CompositeStats* stats = nullptr);

// Transparent: the ray's contribution within this rank's domain, premultiplied: `colour`
// already attenuated by what lies in front of it inside the domain, `transmittance` what the
// domain lets through, `depth` where the ray enters the domain (+inf for no contribution:
// colour 0, transmittance 1). Fragments are blended front to back in depth order (ties by
// colour, then transmittance), which is exact when a ray crosses each rank's domain in one
// interval (convex domains: slabs, boxes). A sum over ranks in "any" order would not be: a
// fragment made of two non-adjacent ones is not a fragment. So the tile owner receives every
// rank's fragments of its tile and sorts them, as OSPRay's distributed frame buffer does.
struct Fragment {
    float depth;
    float colour[3];
    float transmittance;
};
static_assert(sizeof(Fragment) == 20, "Fragment is sent as 5 floats");

// Whether a is blended before b: nearer, or at equal depth the smaller colour, transmittance.
bool in_front(const Fragment& a, const Fragment& b);
// The blend of `fragments` of one pixel, sorted front to back with in_front (empty: +inf, 0, 1).
Fragment blend_front_to_back(std::vector<Fragment>& fragments);

// Collective: composites `local` (width * height fragments, row 0 at the top) over the ranks.
// Each rank sends the fragments that contribute (depth < +inf) of tile r to rank r (one
// MPI_Alltoallv: a rank sends at most one image's fragments and receives at most one tile's from
// each rank, i.e. one image's worth), which blends every pixel's in depth order; then `root`
// gathers the tiles. The result does not depend on the rank count. Returns the composited
// fragments at `root` (empty elsewhere).
std::vector<Fragment> composite_over(const std::vector<Fragment>& local, int width, int height,
                                     const Communicator& comm, int root,
                                     CompositeStats* stats = nullptr);

// The rows of tile `rank` of K for an image of `height` rows: [first, first + count).
struct RowTile {
    int first = 0, count = 0;
};
RowTile row_tile(int height, int ranks, int rank);

} // namespace fluidray::detail
