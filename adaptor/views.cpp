// Shape checks of the C ABI's strided arrays and their conversion to ArrayView (zero copy).
#include "views.hpp"
#include "fluidray/error.hpp"
#include "fluidray/names.hpp"
#include "settings.hpp"
#include <cmath>
#include <cstdint>
#include <limits>
#include <string>

namespace fluidray::detail {

namespace {

[[noreturn]] void fail(const std::string& message) {
    throw Error(Stage::Adaptor, message);
}

// More particles than this cannot be indexed by the model's 32-bit source indices.
constexpr int64_t max_particles = std::numeric_limits<int32_t>::max();

const char* type_name(int32_t t) {
    return name_of(static_cast<ScalarType>(t)); // checked to be in range before any use
}

enum class Allowed { Floats, Ints, Int32, Int64, Any };

// Checks one array slot; `components` is the required count, or 0 for "1 to 4" (attributes).
ArrayView array_view(const fluidray_array& a, const std::string& name, int64_t count,
                     int components, Allowed allowed, bool required) {
    ArrayView v;
    if (a.data == nullptr) {
        if (required && count > 0)
            fail(name + ".data is NULL but " + std::to_string(count) + " elements are expected");
        return v;
    }
    if (a.type < FLUIDRAY_TYPE_FLOAT32 || a.type > FLUIDRAY_TYPE_INT64)
        fail(name + ".type is " + std::to_string(a.type) + ", not a fluidray_type (" +
             value_list<ScalarType>() + ")");
    const bool is_float = a.type == FLUIDRAY_TYPE_FLOAT32 || a.type == FLUIDRAY_TYPE_FLOAT64;
    if (allowed == Allowed::Floats && !is_float)
        fail(name + ".type is " + type_name(a.type) + ", must be float32 or float64");
    if (allowed == Allowed::Ints && is_float)
        fail(name + ".type is " + type_name(a.type) + ", must be int32 or int64");
    if (allowed == Allowed::Int32 && a.type != FLUIDRAY_TYPE_INT32)
        fail(name + ".type is " + type_name(a.type) + ", must be int32");
    if (allowed == Allowed::Int64 && a.type != FLUIDRAY_TYPE_INT64)
        fail(name + ".type is " + type_name(a.type) + ", must be int64");
    int comps = a.components;
    if (components > 0) {
        if (comps == 0) comps = components;
        if (comps != components)
            fail(name + ".components is " + std::to_string(a.components) + ", must be " +
                 std::to_string(components) + " (or 0 for the default)");
    } else {
        if (comps == 0) comps = 1;
        if (comps < 1 || comps > 4)
            fail(name + ".components is " + std::to_string(a.components) + ", must be 1 to 4");
    }
    const int64_t scalar = static_cast<int64_t>(scalar_size(static_cast<ScalarType>(a.type)));
    const int64_t element = scalar * comps;
    if (a.stride != 0 && a.stride < element)
        fail(name + ".stride is " + std::to_string(a.stride) +
             " bytes, smaller than one element (" + std::to_string(element) + " bytes = " +
             std::to_string(comps) + " x " + type_name(a.type) + "); use 0 for packed");
    // Misaligned scalars would be undefined behaviour to read; solvers' arrays never are.
    if (a.stride % scalar != 0)
        fail(name + ".stride is " + std::to_string(a.stride) + " bytes, not a multiple of " +
             std::to_string(scalar) + " (the " + type_name(a.type) + " size)");
    if (reinterpret_cast<std::uintptr_t>(a.data) % static_cast<std::uintptr_t>(scalar) != 0)
        fail(name + ".data is not aligned to " + std::to_string(scalar) + " bytes");
    const int64_t stride = a.stride != 0 ? a.stride : element;
    if (count > 0 && stride > std::numeric_limits<int64_t>::max() / count)
        fail(name + ": stride " + std::to_string(stride) + " times " + std::to_string(count) +
             " elements overflows the address space");
    v.data = a.data;
    v.type = static_cast<ScalarType>(a.type);
    v.stride = a.stride;
    v.components = comps;
    return v;
}

// Since API 0.4: the solver's ghosts and how its lists were built (docs/ABI.md, "Ghosts and
// neighbour lists"). The ghost arrays describe ghosts only and are ignored without any.
void ghost_views(const fluidray_frame& f, ParticleFrame& p) {
    p.ghost_width = checked_length(f.ghost_width, "frame->ghost_width", "length units");
    p.neighbour_radius_h =
        checked_length(f.neighbour_radius, "frame->neighbour_radius", "units of h_i");
    p.neighbour_half = checked_flag(f.neighbour_half, "frame->neighbour_half");
    p.neighbour_self = checked_flag(f.neighbour_self, "frame->neighbour_self");
    const int64_t g = f.ghost_count;
    if (g == 0) return;
    const bool has_owner = f.ghost_owner.data != nullptr;
    if (has_owner != (f.ghost_owner_index.data != nullptr))
        fail(std::string("frame->ghost_owner") + (has_owner ? "_index" : "") +
             ".data is NULL but frame->ghost_owner" + (has_owner ? "" : "_index") +
             " is given; pass both or neither");
    p.ghost_owner = array_view(f.ghost_owner, "frame->ghost_owner", g, 1, Allowed::Int32, false);
    p.ghost_owner_index =
        array_view(f.ghost_owner_index, "frame->ghost_owner_index", g, 1, Allowed::Ints, false);
    p.ghost_periodic =
        array_view(f.ghost_periodic, "frame->ghost_periodic", g, 1, Allowed::Int32, false);
}

} // namespace

FrameInput frame_input(const fluidray_frame& frame) {
    const fluidray_frame* f = &frame;
    if (f->reserved != 0) fail("frame->reserved is " + std::to_string(f->reserved) + ", must be 0");
    if (f->owned_count < 0)
        fail("frame->owned_count is " + std::to_string(f->owned_count) + ", must be >= 0");
    if (f->ghost_count < 0)
        fail("frame->ghost_count is " + std::to_string(f->ghost_count) + ", must be >= 0");
    if (f->owned_count > max_particles || f->ghost_count > max_particles - f->owned_count)
        fail("frame->owned_count + frame->ghost_count = " + std::to_string(f->owned_count) + " + " +
             std::to_string(f->ghost_count) + " exceeds " + std::to_string(max_particles));
    if (!std::isfinite(f->time)) fail("frame->time is not finite");
    if (!std::isfinite(f->solver_step_s))
        fail("frame->solver_step_s is not finite (use -1 for unknown)");
    const int64_t n = f->owned_count + f->ghost_count;

    FrameInput in;
    in.step = f->step;
    in.time = f->time;
    in.solver_step_s = f->solver_step_s;
    in.array_prefix = "frame->";
    ParticleFrame& p = in.particles;
    p.count = static_cast<std::size_t>(f->owned_count);
    p.ghost_count = static_cast<std::size_t>(f->ghost_count);
    p.position = array_view(f->position, "frame->position", n, 3, Allowed::Floats, true);
    p.velocity = array_view(f->velocity, "frame->velocity", n, 3, Allowed::Floats, false);
    p.smoothing_length =
        array_view(f->smoothing_length, "frame->smoothing_length", n, 1, Allowed::Floats, false);
    // A rank without particles (an empty slab) need not say anything about h.
    if (n > 0 && p.smoothing_length.empty() &&
        !(f->constant_h > 0.0 && std::isfinite(f->constant_h)))
        fail("frame->smoothing_length.data is NULL and frame->constant_h is " +
             std::to_string(f->constant_h) + "; give one of them (h > 0)");
    p.constant_h = f->constant_h;
    p.kind = array_view(f->kind, "frame->kind", n, 1, Allowed::Ints, false);

    if (f->attribute_count < 0)
        fail("frame->attribute_count is " + std::to_string(f->attribute_count) + ", must be >= 0");
    if (f->attribute_count > 0 && f->attributes == nullptr)
        fail("frame->attributes is NULL but frame->attribute_count is " +
             std::to_string(f->attribute_count));
    if (f->attribute_count > 1024)
        fail("frame->attribute_count is " + std::to_string(f->attribute_count) +
             ", more than 1024");
    p.attributes.reserve(static_cast<std::size_t>(f->attribute_count));
    for (int64_t k = 0; k < f->attribute_count; ++k) {
        const fluidray_attribute& a = f->attributes[k];
        const std::string slot = "frame->attributes[" + std::to_string(k) + "]";
        if (a.name == nullptr || a.name[0] == '\0') fail(slot + ".name is NULL or empty");
        NamedArray na;
        na.name = a.name;
        na.view =
            array_view(a.array, slot + ".array ('" + na.name + "')", n, 0, Allowed::Any, true);
        if (na.view.empty() && n > 0) fail(slot + ".array.data is NULL");
        p.attributes.push_back(std::move(na));
    }

    const bool has_off = f->neighbour_offsets.data != nullptr;
    const bool has_idx = f->neighbour_indices.data != nullptr;
    if (has_off != has_idx)
        fail(std::string("frame->neighbour_") + (has_off ? "indices" : "offsets") +
             ".data is NULL but frame->neighbour_" + (has_off ? "offsets" : "indices") +
             " is given; pass both or neither");
    if (has_off) {
        p.neighbour_offsets = array_view(f->neighbour_offsets, "frame->neighbour_offsets",
                                         f->owned_count + 1, 1, Allowed::Ints, true);
        // The number of indices is only known from the last offset; check the view shape here.
        p.neighbour_indices =
            array_view(f->neighbour_indices, "frame->neighbour_indices", 1, 1, Allowed::Ints, true);
    }
    ghost_views(*f, p);
    // Since API 0.6: global ids, owned + ghosts (int64; validate() checks the values).
    p.particle_id = array_view(f->particle_id, "frame->particle_id", n, 1, Allowed::Int64, false);
    return in;
}

TriangleMesh triangles_from_arrays(const fluidray_array* vertices, int64_t vertex_count,
                                   const fluidray_array* indices, int64_t triangle_count,
                                   const float rgb[3]) {
    if (vertices == nullptr) fail("vertices is NULL");
    if (indices == nullptr) fail("indices is NULL");
    if (vertex_count < 0)
        fail("vertex_count is " + std::to_string(vertex_count) + ", must be >= 0");
    if (triangle_count < 0)
        fail("triangle_count is " + std::to_string(triangle_count) + ", must be >= 0");
    if (vertex_count > max_particles) fail("vertex_count exceeds " + std::to_string(max_particles));
    if (triangle_count > max_particles / 3)
        fail("triangle_count exceeds " + std::to_string(max_particles / 3));
    const ArrayView v = array_view(*vertices, "vertices", vertex_count, 3, Allowed::Floats, true);
    const ArrayView t = array_view(*indices, "indices", triangle_count, 3, Allowed::Ints, true);
    TriangleMesh mesh;
    if (rgb != nullptr) {
        for (int c = 0; c < 3; ++c)
            if (!(rgb[c] >= 0.0f && rgb[c] <= 1.0f))
                fail("rgb[" + std::to_string(c) + "] is " + std::to_string(rgb[c]) +
                     ", must be in [0, 1]");
        mesh.colour = {rgb[0], rgb[1], rgb[2]};
    }
    mesh.vertices.reserve(static_cast<std::size_t>(vertex_count));
    for (int64_t i = 0; i < vertex_count; ++i) {
        const Eigen::Vector3d p = v.vec3(static_cast<std::size_t>(i));
        if (!p.allFinite()) fail("vertices has a non-finite value at vertex " + std::to_string(i));
        mesh.vertices.push_back(p.cast<float>());
    }
    mesh.indices.reserve(static_cast<std::size_t>(triangle_count) * 3);
    for (int64_t i = 0; i < triangle_count; ++i)
        for (int c = 0; c < 3; ++c) {
            const int64_t j = t.get_int(static_cast<std::size_t>(i), c);
            if (j < 0 || j >= vertex_count)
                fail("indices of triangle " + std::to_string(i) + " has vertex " +
                     std::to_string(j) + ", outside 0.." + std::to_string(vertex_count - 1));
            mesh.indices.push_back(static_cast<uint32_t>(j));
        }
    return mesh;
}

} // namespace fluidray::detail
