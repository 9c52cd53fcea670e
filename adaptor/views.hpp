// Zero-copy views: a fluidray_frame (or triangle arrays) of the C ABI checked and turned into the
// C++ API's ParticleFrame / TriangleMesh. Errors name the C argument ("frame->velocity.stride").
#pragma once
#include "fluidray/fluidray.h"
#include "fluidray/frame.hpp"
#include "fluidray/render.hpp"

namespace fluidray::detail {

// Checks the shape of every array of *frame (pointers, types, components, strides, alignment,
// counts) and returns views of them; nothing is copied. Throws Error(Stage::Adaptor).
ParticleFrame frame_views(const fluidray_frame* frame);

// frame_views, then fluidray::validate on the data (NaN, h <= 0, kind codes, neighbour indices),
// its messages naming the C argument ("frame->position"). Throws Error(Stage::Input).
ParticleFrame checked_frame(const fluidray_frame* frame);

// Copies triangles from strided arrays (vertices 3 x float, indices 3 x int per triangle),
// checking every index. Throws Error(Stage::Adaptor) naming the argument.
TriangleMesh triangles_from_arrays(const fluidray_array* vertices, int64_t vertex_count,
                                   const fluidray_array* indices, int64_t triangle_count,
                                   const float rgb[3]);

} // namespace fluidray::detail
