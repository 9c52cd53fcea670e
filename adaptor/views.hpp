// Zero-copy views: a fluidray_frame (or triangle arrays) of the C ABI checked and turned into the
// C++ API's FrameInput / TriangleMesh. Errors name the C argument ("frame->velocity.stride").
#pragma once
#include "fluidray/fluidray.h"
#include "fluidray/frame.hpp"
#include "fluidray/insitu.hpp"
#include "fluidray/render.hpp"

namespace fluidray::detail {

// Checks the shape of every array of `frame` (pointers, types, components, strides, alignment,
// counts, finite time) and returns views of them with the step's numbers, the arrays named as
// the caller knows them ("frame->"); nothing is copied. The data are checked by
// fluidray::validate (in the engine, or the stub). Throws Error(Stage::Adaptor).
FrameInput frame_input(const fluidray_frame& frame);

// Copies triangles from strided arrays (vertices 3 x float, indices 3 x int per triangle),
// checking every index. Throws Error(Stage::Adaptor) naming the argument.
TriangleMesh triangles_from_arrays(const fluidray_array* vertices, int64_t vertex_count,
                                   const fluidray_array* indices, int64_t triangle_count,
                                   const float rgb[3]);

} // namespace fluidray::detail
