// coupling.cpp — the mock solver's in-situ coupling through the C ABI
// (include/fluidray/fluidray.h): strided views straight into the solver's array of structs, its
// ghosts and neighbour lists.
#include "coupling.hpp"

#include "fluidray/fluidray.h"
#include "fluidray/names.hpp"

#include <algorithm>
#include <cstddef>
#include <cstdio>
#include <cstring>
#include <sstream>
#include <vector>

namespace fluidray::mock {

struct Coupling::Impl {
    fluidray_context ctx = nullptr;
    CouplingOptions options;
    double ghost_width = 0.0; // m
    int rank = 0;
    int64_t failures = 0;
    std::vector<double> blocked_s; // per fluidray_execute call, from fluidray_info
};

namespace {

fluidray_array view(const void* data, fluidray_type type, int components, std::ptrdiff_t stride) {
    fluidray_array a;
    a.data = data;
    a.type = type;
    a.components = components;
    a.stride = stride;
    return a;
}

// The C code of a name from the C++ API's one table (the values are pinned equal).
template <class E> int32_t code_of(const std::string& name) {
    E value{};
    parse_name(name, value); // main.cpp admits only the table's names
    return static_cast<int32_t>(value);
}

// step < 0: the call belongs to no step.
void report(int rank, const char* call, fluidray_status s, fluidray_context ctx, int64_t step) {
    const std::string at = step >= 0 ? " at step " + std::to_string(step) : "";
    std::fprintf(stderr, "fluidray-mock-solver: rank %d: %s failed%s: %s: %s\n", rank, call,
                 at.c_str(), fluidray_status_string(s), fluidray_get_last_error(ctx));
}

} // namespace

Coupling::Coupling(const CouplingOptions& o, MPI_Comm comm) : impl_(std::make_unique<Impl>()) {
    MPI_Comm_rank(comm, &impl_->rank);
    impl_->options = o;
    // fluidray_config_init sets every field (and struct_size) to its default, fields of later
    // ABI versions included; the solver sets what it wants, one line per field.
    fluidray_config c;
    fluidray_config_init(&c);
    c.comm = static_cast<int32_t>(MPI_Comm_c2f(comm));
    c.width = o.width;
    c.height = o.height;
    c.mode = code_of<RenderMode>(o.mode);
    c.threads = o.threads;
    c.every = 1; // the solver calls only on the steps it wants drawn
    c.out_dir = o.out_dir.empty() ? nullptr : o.out_dir.c_str();
    c.color_by = o.color_by.empty() ? nullptr : o.color_by.c_str();
    c.colormap = code_of<Colormap>(o.colormap);
    c.distribution = code_of<Distribution>(o.distribution);
    if (o.camera_tank) {
        // A fixed oblique view of the whole tank, so frames of one run line up as a movie.
        c.camera_auto = 0;
        const double* b = o.box;
        const double target[3] = {0.45 * b[0], 0.25 * b[1], 0.5 * b[2]};
        const double eye[3] = {target[0] + 0.2 * b[0], target[1] + 0.75 * b[1],
                               target[2] + 1.1 * b[0]};
        for (int a = 0; a < 3; ++a) {
            c.eye[a] = eye[a];
            c.target[a] = target[a];
        }
        c.up[0] = 0;
        c.up[1] = 1;
        c.up[2] = 0;
        c.fov_deg = 40.0;
    }
    if (!o.serve.empty()) c.serve_endpoint = o.serve.c_str();
    if (!o.secret_key_file.empty()) {
        c.serve_secret_key_file = o.secret_key_file.c_str();
        c.serve_allow_list_file = o.allow_list_file.c_str();
    }
    c.async = o.async ? 1 : 0;
    c.tolerance = o.tolerance;
    const fluidray_status s = fluidray_context_create(&c, &impl_->ctx);
    if (s != FLUIDRAY_SUCCESS) {
        std::fprintf(
            stderr, "fluidray-mock-solver: rank %d: fluidray_context_create failed: %s: %s (%s)\n",
            impl_->rank, fluidray_status_string(s), fluidray_get_last_error(nullptr),
            o.serve.empty() ? "running without visualisation" : "nothing to serve: stopping");
        impl_->ctx = nullptr;
        return;
    }
    if (o.tank_geometry) {
        // The tank's floor (y = 0), left wall (x = 0) and back wall (z = 0, none when the fluid
        // wraps around in z): they catch the fluid's shadows and AO and never hide it from the
        // fixed camera in front (+z).
        const float X = static_cast<float>(o.box[0]), Y = static_cast<float>(o.box[1]),
                    Z = static_cast<float>(o.box[2]);
        const float v[7][3] = {{0, 0, 0}, {X, 0, 0}, {X, 0, Z}, {0, 0, Z},
                               {X, Y, 0}, {0, Y, 0}, {0, Y, Z}};
        const int32_t tri[6][3] = {{0, 2, 1}, {0, 3, 2}, {0, 5, 6},
                                   {0, 6, 3}, {0, 1, 4}, {0, 4, 5}};
        const fluidray_array vertices = view(v, FLUIDRAY_TYPE_FLOAT32, 3, 0);
        const fluidray_array indices = view(tri, FLUIDRAY_TYPE_INT32, 3, 0);
        const float grey[3] = {0.75f, 0.75f, 0.72f};
        const fluidray_status t =
            fluidray_add_triangles(impl_->ctx, &vertices, 7, &indices, o.periodic_z ? 4 : 6, grey);
        if (t != FLUIDRAY_SUCCESS) report(impl_->rank, "fluidray_add_triangles", t, impl_->ctx, -1);
    }
}

Coupling::~Coupling() {
    if (impl_->ctx) fluidray_context_destroy(impl_->ctx);
}

bool Coupling::active() const {
    return impl_->ctx != nullptr;
}

bool Coupling::visualise(int64_t step, double time, double solver_step_s,
                         const std::vector<Particle>& parts, std::size_t owned,
                         const GhostPlan& ghosts, const NeighbourLists& lists) {
    if (!impl_->ctx) return true;
    const Particle* base = parts.data();
    const std::ptrdiff_t stride = static_cast<std::ptrdiff_t>(sizeof(Particle));
    fluidray_frame f;
    fluidray_frame_init(&f);
    f.step = step;
    f.time = time;
    f.solver_step_s = solver_step_s;
    f.owned_count = static_cast<int64_t>(owned);
    f.ghost_count = static_cast<int64_t>(ghosts.ghosts);
    f.position = view(base ? base->x : nullptr, FLUIDRAY_TYPE_FLOAT64, 3, stride);
    f.velocity = view(base ? base->v : nullptr, FLUIDRAY_TYPE_FLOAT64, 3, stride);
    f.smoothing_length = view(base ? &base->h_vis : nullptr, FLUIDRAY_TYPE_FLOAT64, 1, stride);
    f.kind = view(base ? &base->kind : nullptr, FLUIDRAY_TYPE_INT32, 1, stride);
    const fluidray_attribute attributes[3] = {
        {"speed", view(base ? &base->speed : nullptr, FLUIDRAY_TYPE_FLOAT64, 1, stride)},
        {"pressure", view(base ? &base->p : nullptr, FLUIDRAY_TYPE_FLOAT64, 1, stride)},
        {"density", view(base ? &base->rho : nullptr, FLUIDRAY_TYPE_FLOAT64, 1, stride)},
    };
    f.attributes = attributes;
    f.attribute_count = 3;
    const CouplingOptions& o = impl_->options;
    if (o.ghost_ids == "owner") {
        f.ghost_owner = view(ghosts.owner.data(), FLUIDRAY_TYPE_INT32, 1, 0);
        f.ghost_owner_index = view(ghosts.owner_index.data(), FLUIDRAY_TYPE_INT32, 1, 0);
    }
    // The ghosts' global ids: the particle's own id field, which every ghost copy carries.
    if (o.ghost_ids == "global")
        f.particle_id = view(base ? &base->id : nullptr, FLUIDRAY_TYPE_INT64, 1, stride);
    if (ghosts.period > 0.0)
        f.ghost_periodic = view(ghosts.periodic.data(), FLUIDRAY_TYPE_INT32, 1, 0);
    f.ghost_width = impl_->ghost_width;
    if (o.neighbours) {
        f.neighbour_offsets = view(lists.offsets.data(), FLUIDRAY_TYPE_INT32, 1, 0);
        f.neighbour_indices = view(lists.indices.data(), FLUIDRAY_TYPE_INT32, 1, 0);
        f.neighbour_radius = o.list_radius_h;
        f.neighbour_half = o.half_lists ? 1 : 0;
    }
    const fluidray_status s = fluidray_execute(impl_->ctx, &f);
    fluidray_info info;
    if (fluidray_get_info(impl_->ctx, &info) == FLUIDRAY_SUCCESS)
        impl_->blocked_s.push_back(info.blocked_s);
    if (s != FLUIDRAY_SUCCESS) {
        ++impl_->failures;
        report(impl_->rank, "fluidray_execute", s, impl_->ctx, step);
        return false;
    }
    return true;
}

double Coupling::ghost_width_needed(double h_max) {
    if (!impl_->ctx) return 0.0;
    double width = 0.0;
    const fluidray_status s = fluidray_ghost_width_needed(impl_->ctx, h_max, &width);
    if (s != FLUIDRAY_SUCCESS) {
        report(impl_->rank, "fluidray_ghost_width_needed", s, impl_->ctx, -1);
        return 0.0;
    }
    return width;
}

void Coupling::set_ghost_width(double width) {
    impl_->ghost_width = width;
}

SolverCommand Coupling::next_command() {
    SolverCommand out;
    if (!impl_->ctx) return out;
    fluidray_command c;
    const fluidray_status s = fluidray_next_command(impl_->ctx, &c);
    if (s != FLUIDRAY_SUCCESS) {
        report(impl_->rank, "fluidray_next_command", s, impl_->ctx, -1);
        return out;
    }
    switch (c.kind) {
    case FLUIDRAY_COMMAND_PAUSE:
        out.kind = SolverCommand::Kind::pause;
        break;
    case FLUIDRAY_COMMAND_RESUME:
        out.kind = SolverCommand::Kind::resume;
        break;
    case FLUIDRAY_COMMAND_STOP:
        out.kind = SolverCommand::Kind::stop;
        break;
    case FLUIDRAY_COMMAND_SET:
        out.kind = SolverCommand::Kind::set;
        break;
    default:
        return out; // NONE, or a kind of a later API this solver does not know
    }
    out.seq = c.seq;
    out.value = c.value;
    out.name.assign(c.name, strnlen(c.name, sizeof c.name));
    return out;
}

void Coupling::declare_parameter(const char* name, double min, double max, double value,
                                 const char* description) {
    if (!impl_->ctx) return;
    const fluidray_status s =
        fluidray_declare_parameter(impl_->ctx, name, min, max, value, description);
    if (s != FLUIDRAY_SUCCESS) report(impl_->rank, "fluidray_declare_parameter", s, impl_->ctx, -1);
}

std::string Coupling::server_endpoint() const {
    const char* e = nullptr;
    if (!impl_->ctx || fluidray_get_server_endpoint(impl_->ctx, &e) != FLUIDRAY_SUCCESS || !e)
        return "";
    return e;
}

bool Coupling::wait() {
    if (!impl_->ctx) return true;
    const fluidray_status s = fluidray_wait(impl_->ctx);
    if (s == FLUIDRAY_SUCCESS) return true;
    ++impl_->failures;
    report(impl_->rank, "fluidray_wait", s, impl_->ctx, -1);
    return false;
}

double Coupling::blocked_median_s() const {
    std::vector<double> b = impl_->blocked_s;
    if (b.empty()) return 0.0;
    const std::size_t mid = b.size() / 2;
    std::nth_element(b.begin(), b.begin() + static_cast<std::ptrdiff_t>(mid), b.end());
    if (b.size() % 2) return b[mid];
    const double upper = b[mid];
    return 0.5 *
           (upper + *std::max_element(b.begin(), b.begin() + static_cast<std::ptrdiff_t>(mid)));
}

int64_t Coupling::frames_skipped() const {
    fluidray_info info;
    if (!impl_->ctx || fluidray_get_info(impl_->ctx, &info) != FLUIDRAY_SUCCESS) return 0;
    return info.frames_skipped;
}

std::string Coupling::summary() const {
    std::ostringstream os;
    os << "fluidray " << fluidray_version_string();
    if (!impl_->ctx) {
        os << ": no context (visualisation off)";
        return os.str();
    }
    fluidray_info info;
    if (fluidray_get_info(impl_->ctx, &info) == FLUIDRAY_SUCCESS)
        os << ": " << info.frames_processed << " frames processed, " << info.frames_rendered
           << " rendered, last preprocess " << info.preprocess_s << " s, render " << info.render_s
           << " s, failures " << impl_->failures;
    return os.str();
}

} // namespace fluidray::mock
