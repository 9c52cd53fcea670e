// InSitu: one fluidray_context; execute() hands numpy arrays over as fluidray_array views.
#include "insitu.hpp"
#include "arrays.hpp"
#include "fluidray/fluidray.h"
#include "fluidray/names.hpp"
#include "fluidray/render.hpp"
#include <cstring>
#include <optional>
#include <pybind11/eigen.h>
#include <pybind11/stl.h>

namespace fluidray::python {

namespace {

void check(fluidray_status status, fluidray_context ctx) {
    if (status != FLUIDRAY_SUCCESS) throw StatusError{status, fluidray_get_last_error(ctx)};
}

// Calls the C ABI function `call` (which may wait for a background frame) with the GIL
// released, then turns its status into an exception.
template <class F> void unlocked(fluidray_context ctx, F&& call) {
    fluidray_status status;
    {
        py::gil_scoped_release released;
        status = call();
    }
    check(status, ctx);
}

fluidray_array c_array(const ArrayView& v) {
    return {v.data, static_cast<int32_t>(v.type), v.components, v.stride};
}

template <class E> int32_t parse(const char* what, const std::string& text) {
    E value{};
    if (!parse_name(text, value))
        throw py::value_error(std::string(what) + " must be " + name_list<E>() + ", got '" + text +
                              "'");
    return static_cast<int32_t>(value);
}

class InSitu {
  public:
    InSitu(const std::optional<std::string>& out_dir, int every, int width, int height,
           const std::string& mode, const std::optional<std::string>& color_by,
           const std::string& colormap, const std::optional<std::pair<double, double>>& range,
           const std::optional<Camera>& camera, int threads, bool write_images, bool write_stats,
           bool keep_image, const std::optional<std::string>& serve, bool asynchronous,
           double tolerance, int comm) {
        fluidray_config c;
        fluidray_config_init(&c);
        c.comm = comm;
        c.every = every;
        c.width = width;
        c.height = height;
        c.mode = parse<RenderMode>("mode", mode);
        c.colormap = parse<Colormap>("colormap", colormap);
        c.out_dir = out_dir ? out_dir->c_str() : nullptr;
        c.color_by = color_by ? color_by->c_str() : nullptr;
        if (range) {
            c.auto_range = 0;
            c.range_min = range->first;
            c.range_max = range->second;
        }
        if (camera) {
            c.camera_auto = 0;
            for (int i = 0; i < 3; ++i) {
                c.eye[i] = camera->eye[i];
                c.target[i] = camera->target[i];
                c.up[i] = camera->up[i];
            }
            c.fov_deg = camera->fov_deg;
        }
        c.threads = threads;
        c.write_images = write_images;
        c.write_stats = write_stats;
        c.keep_image = keep_image;
        c.serve_endpoint = serve ? serve->c_str() : nullptr;
        c.async = asynchronous;
        c.tolerance = tolerance;
        check(fluidray_context_create(&c, &ctx_), nullptr);
    }
    ~InSitu() { close(); }

    void close() {
        if (ctx_ == nullptr) return;
        py::gil_scoped_release unlocked; // waits for a background frame
        fluidray_context_destroy(ctx_);
        ctx_ = nullptr;
    }

    fluidray_context ctx() const {
        if (ctx_ == nullptr) throw py::value_error("the InSitu context is closed");
        return ctx_;
    }

    void execute(int64_t step, const py::object& positions, const py::object& h,
                 const py::object& velocities, const py::object& kinds,
                 const py::object& attributes, double time, double solver_step_s) {
        const fluidray_context c = ctx();
        const NumpyFrame input = numpy_frame(positions, h, velocities, kinds, attributes);
        const ParticleFrame& p = input.frame;
        fluidray_frame f;
        fluidray_frame_init(&f);
        f.step = step;
        f.time = time;
        f.solver_step_s = solver_step_s;
        f.owned_count = static_cast<int64_t>(p.count);
        f.constant_h = p.constant_h;
        f.position = c_array(p.position);
        if (!p.velocity.empty()) f.velocity = c_array(p.velocity);
        if (!p.smoothing_length.empty()) f.smoothing_length = c_array(p.smoothing_length);
        if (!p.kind.empty()) f.kind = c_array(p.kind);
        std::vector<fluidray_attribute> attrs;
        for (const NamedArray& a : p.attributes)
            attrs.push_back({a.name.c_str(), c_array(a.view)});
        f.attributes = attrs.empty() ? nullptr : attrs.data();
        f.attribute_count = static_cast<int64_t>(attrs.size());
        unlocked(c, [&] { return fluidray_execute(c, &f); });
    }

    void wait() {
        const fluidray_context c = ctx();
        unlocked(c, [&] { return fluidray_wait(c); });
    }

    void render_again() {
        const fluidray_context c = ctx();
        unlocked(c, [&] { return fluidray_render_again(c); });
    }

    // A copy: the C ABI's image is valid only until the next frame.
    py::object image() const {
        const uint8_t* rgba = nullptr;
        int32_t w = 0, h = 0;
        check(fluidray_get_image(ctx(), &rgba, &w, &h), ctx_);
        if (rgba == nullptr) return py::none();
        py::array_t<uint8_t> out({h, w, 4});
        std::memcpy(out.mutable_data(), rgba, static_cast<std::size_t>(w) * h * 4);
        return std::move(out);
    }

    py::dict info() const {
        fluidray_info i;
        check(fluidray_get_info(ctx(), &i), ctx_);
        py::dict d;
        d["last_status"] = i.last_status;
        d["execute_calls"] = i.execute_calls;
        d["frames_processed"] = i.frames_processed;
        d["frames_rendered"] = i.frames_rendered;
        d["frames_failed"] = i.frames_failed;
        d["frames_skipped"] = i.frames_skipped;
        d["frames_published"] = i.frames_published;
        d["last_step"] = i.last_step;
        d["last_time"] = i.last_time;
        d["last_particles"] = i.last_particles;
        d["thick_particles"] = i.thick_particles;
        d["preprocess_s"] = i.preprocess_s;
        d["render_s"] = i.render_s;
        d["gather_s"] = i.gather_s;
        d["blocked_s"] = i.blocked_s;
        d["server_clients"] = i.server_clients;
        d["rank"] = i.rank;
        d["size"] = i.size;
        d["async"] = bool(i.async);
        return d;
    }

    std::string endpoint() const {
        const char* e = nullptr;
        check(fluidray_get_server_endpoint(ctx(), &e), ctx_);
        return e ? e : "";
    }

    py::object next_command() {
        const fluidray_context c = ctx();
        fluidray_command cmd;
        unlocked(c, [&] { return fluidray_next_command(c, &cmd); });
        static const char* const kinds[] = {"none", "pause", "resume", "stop", "set"};
        if (cmd.kind == FLUIDRAY_COMMAND_NONE) return py::none();
        py::dict d;
        d["kind"] = cmd.kind >= 0 && cmd.kind <= 4 ? kinds[cmd.kind] : "unknown";
        d["seq"] = cmd.seq;
        if (cmd.kind == FLUIDRAY_COMMAND_SET) {
            d["name"] = std::string(cmd.name);
            d["value"] = cmd.value;
        }
        return std::move(d);
    }

    void declare_parameter(const std::string& name, double lo, double hi, double value,
                           const std::string& description) {
        check(fluidray_declare_parameter(ctx(), name.c_str(), lo, hi, value, description.c_str()),
              ctx_);
    }

    void set_camera(const std::optional<Camera>& camera) {
        if (!camera) {
            check(fluidray_set_camera_auto(ctx()), ctx_);
            return;
        }
        check(fluidray_set_camera(ctx(), camera->eye.data(), camera->target.data(),
                                  camera->up.data(), camera->fov_deg),
              ctx_);
    }
    void set_mode(const std::string& mode) {
        check(fluidray_set_mode(ctx(), static_cast<fluidray_mode>(parse<RenderMode>("mode", mode))),
              ctx_);
    }
    void set_image_size(int w, int h) { check(fluidray_set_image_size(ctx(), w, h), ctx_); }
    void set_color_map(const std::optional<std::string>& name, const std::string& colormap,
                       const std::optional<std::pair<double, double>>& range) {
        check(fluidray_set_color_map(
                  ctx(), name ? name->c_str() : nullptr,
                  static_cast<fluidray_colormap>(parse<Colormap>("colormap", colormap)),
                  range ? range->first : 0.0, range ? range->second : 1.0, range ? 0 : 1),
              ctx_);
    }
    void set_output(const std::optional<std::string>& out_dir, bool images, bool stats) {
        check(fluidray_set_output(ctx(), out_dir ? out_dir->c_str() : nullptr, images, stats),
              ctx_);
    }

  private:
    fluidray_context ctx_ = nullptr;
};

} // namespace

void bind_insitu(py::module_& m) {
    py::class_<InSitu>(m, "InSitu",
                       "An in-situ context (the C ABI's fluidray_context) for a Python solver.")
        .def(py::init<const std::optional<std::string>&, int, int, int, const std::string&,
                      const std::optional<std::string>&, const std::string&,
                      const std::optional<std::pair<double, double>>&,
                      const std::optional<Camera>&, int, bool, bool, bool,
                      const std::optional<std::string>&, bool, double, int>(),
             py::kw_only(), py::arg("out_dir") = py::none(), py::arg("every") = 1,
             py::arg("width") = 1920, py::arg("height") = 1080, py::arg("mode") = "opaque",
             py::arg("color_by") = py::none(), py::arg("colormap") = "viridis",
             py::arg("range") = py::none(), py::arg("camera") = py::none(),
             py::arg("threads") = 0, py::arg("write_images") = true,
             py::arg("write_stats") = true, py::arg("keep_image") = false,
             py::arg("serve") = py::none(), py::arg("asynchronous") = false,
             py::arg("tolerance") = 0.0, py::arg("comm") = FLUIDRAY_COMM_NONE)
        .def("execute", &InSitu::execute, py::arg("step"), py::arg("positions"), py::kw_only(),
             py::arg("h"), py::arg("velocities") = py::none(), py::arg("kinds") = py::none(),
             py::arg("attributes") = py::none(), py::arg("time") = 0.0,
             py::arg("solver_step_s") = -1.0,
             "Hands one timestep over (fluidray_execute, GIL released): skipped unless "
             "step % every == 0; writes out_dir/frame_%06d.png and a stats.jsonl line.")
        .def("wait", &InSitu::wait, "Waits for an asynchronous frame (fluidray_wait).")
        .def("render_again", &InSitu::render_again,
             "Renders the last model with the current view (fluidray_render_again).")
        .def_property_readonly("image", &InSitu::image,
                               "The last image, (H, W, 4) uint8 (a copy), or None.")
        .def_property_readonly("info", &InSitu::info, "fluidray_get_info as a dict.")
        .def_property_readonly("endpoint", &InSitu::endpoint,
                               "The frame server's bound endpoint, '' without one.")
        .def("next_command", &InSitu::next_command,
             "The next steering command for the solver as a dict, or None.")
        .def("declare_parameter", &InSitu::declare_parameter, py::arg("name"), py::arg("min"),
             py::arg("max"), py::arg("value"), py::arg("description") = "")
        .def("set_camera", &InSitu::set_camera, py::arg("camera"),
             "An explicit Camera, or None for the automatic one.")
        .def("set_mode", &InSitu::set_mode, py::arg("mode"))
        .def("set_image_size", &InSitu::set_image_size, py::arg("width"), py::arg("height"))
        .def("set_color_map", &InSitu::set_color_map, py::arg("color_by"),
             py::arg("colormap") = "viridis", py::arg("range") = py::none())
        .def("set_output", &InSitu::set_output, py::arg("out_dir"), py::arg("write_images") = true,
             py::arg("write_stats") = true)
        .def("close", &InSitu::close, "Destroys the context (waits for a background frame).")
        .def("__enter__", [](InSitu& s) -> InSitu& { return s; })
        .def("__exit__", [](InSitu& s, py::args) { s.close(); });
}

} // namespace fluidray::python
