// fluidray._core: preprocess numpy particle arrays into a Model and ray trace it into numpy
// images, in-process, with the GIL released while the library works. The Python layer
// (fluidray/__init__.py) adds the one-call render() and re-exports; fluidray/__init__.pyi types it.
#include "arrays.hpp"
#include "fluidray/error.hpp"
#include "fluidray/io.hpp"
#include "fluidray/names.hpp"
#include "fluidray/preprocess.hpp"
#include "fluidray/render.hpp"
#include "fluidray/stats.hpp"
#include "insitu.hpp"
#include <chrono>
#include <memory>
#include <mutex>
#include <omp.h>
#include <optional>
#include <pybind11/eigen.h>
#include <pybind11/stl.h>

namespace fluidray::python {

namespace {

// A preprocessed frame: the surface model, the values of every attribute at its thick
// particles (read once, during preprocess, so the solver may overwrite its arrays afterwards)
// and the Embree scene of the attribute rendered last (camera, mode or size changes reuse it).
struct Model {
    SurfaceModel surface;
    std::vector<std::pair<std::string, std::vector<float>>> attributes;
    std::mutex mutex; // one render at a time builds or uses `scene`
    std::unique_ptr<Scene> scene;
    std::string scene_attribute;
};

// A rendered image: the C++ buffers, shared by the numpy arrays that view them.
struct PyImage {
    std::shared_ptr<Image> image;
    py::array rgba, depth;
    py::object stats;
};

py::object json_loads(const std::string& text) {
    return py::module_::import("json").attr("loads")(text);
}

// A numpy array viewing `data`, a buffer inside *owner: the array's capsule holds a reference
// to the owner, which keeps the C++ buffer alive as long as any array views it.
template <class Owner, class T>
py::array view_array(const std::shared_ptr<Owner>& owner, std::vector<T>& data,
                     std::vector<py::ssize_t> shape) {
    auto* ref = new std::shared_ptr<Owner>(owner);
    py::capsule base(ref, [](void* p) { delete static_cast<std::shared_ptr<Owner>*>(p); });
    return py::array_t<T>(shape, data.data(), base);
}

// A particle file as preprocess()'s keyword arguments, views of the reader's arrays.
py::dict read_particles_py(const std::string& path) {
    auto data = std::make_shared<ParticleData>();
    {
        py::gil_scoped_release unlocked;
        *data = read_particles(path);
    }
    const auto n = static_cast<py::ssize_t>(data->count());
    py::dict out;
    out["positions"] = view_array(data, data->position, {n, 3});
    out["velocities"] = data->velocity.empty() ? py::object(py::none())
                                               : py::object(view_array(data, data->velocity, {n, 3}));
    out["h"] = data->smoothing_length.empty()
                   ? py::object(py::none())
                   : py::object(view_array(data, data->smoothing_length, {n}));
    out["kinds"] = data->kind.empty() ? py::object(py::none())
                                      : py::object(view_array(data, data->kind, {n}));
    py::dict attributes;
    for (std::size_t i = 0; i < data->attribute_names.size(); ++i)
        attributes[py::str(data->attribute_names[i])] = view_array(data, data->attributes[i], {n});
    out["attributes"] = attributes;
    return out;
}

const std::vector<float>* find_attribute(const Model& m, const std::string& name,
                                         std::string* canonical) {
    for (const auto& [n, values] : m.attributes) {
        bool same = n.size() == name.size();
        for (std::size_t i = 0; same && i < n.size(); ++i)
            same = std::tolower(static_cast<unsigned char>(n[i])) ==
                   std::tolower(static_cast<unsigned char>(name[i]));
        if (same) {
            *canonical = n;
            return &values;
        }
    }
    return nullptr;
}

Camera auto_camera(const SurfaceModel& m, double aspect, double fov) {
    const AABB b = m.bounds_all();
    if (b.empty()) throw py::value_error("the model is empty: there is nothing to frame");
    return Camera::frame(m.origin + b.lo.cast<double>(), m.origin + b.hi.cast<double>(), aspect,
                         fov);
}

std::shared_ptr<Model> preprocess_arrays(const py::object& positions, const py::object& h,
                                         const py::object& velocities, const py::object& kinds,
                                         const py::object& attributes, double iso, int threads,
                                         uint64_t seed) {
    NumpyFrame input = numpy_frame(positions, h, velocities, kinds, attributes);
    const ParticleFrame& frame = input.frame;
    if (frame.count == 0) throw py::value_error("empty frame: positions has no particles");
    auto model = std::make_shared<Model>();
    {
        py::gil_scoped_release unlocked;
        // validate() checks a colour attribute only when it is named: name each once.
        ValidateOptions options;
        validate(frame, options);
        for (const NamedArray& a : frame.attributes) {
            options.color_by = a.name;
            validate(frame, options);
        }
        PreprocessConfig config;
        config.iso = iso;
        config.threads = threads;
        config.seed = seed;
        config.validated = true;
        model->surface = preprocess(frame, config);
        for (const NamedArray& a : frame.attributes) {
            attach_attribute(model->surface, frame, a.name);
            model->attributes.emplace_back(a.name, std::move(model->surface.attribute));
        }
        attach_attribute(model->surface, frame, "");
    }
    return model;
}

PyImage render_model(Model& model, const std::optional<Camera>& camera, int width, int height,
                     const std::string& mode, const std::optional<std::string>& color_by,
                     const std::string& colormap, const std::optional<std::pair<double, double>>& range,
                     double tolerance, bool reference, int threads) {
    RenderConfig config;
    if (width < 1 || height < 1 || width > 16384 || height > 16384)
        throw py::value_error("width and height must be 1 to 16384 pixels, got " +
                              std::to_string(width) + "x" + std::to_string(height));
    config.width = width;
    config.height = height;
    if (!parse_name(mode, config.mode))
        throw py::value_error("mode must be " + name_list<RenderMode>() + ", got '" + mode + "'");
    if (!parse_name(colormap, config.colormap))
        throw py::value_error("colormap must be " + name_list<Colormap>() + ", got '" + colormap +
                              "'");
    std::string attribute;
    const std::vector<float>* values = nullptr;
    if (color_by && !color_by->empty()) {
        values = find_attribute(model, *color_by, &attribute);
        if (values == nullptr) {
            std::string names;
            for (const auto& a : model.attributes)
                names += (names.empty() ? "" : ", ") + a.first;
            throw py::value_error("unknown color_by '" + *color_by + "': the model has " +
                                  (names.empty() ? "no attributes" : names));
        }
        config.colour_map = true;
    }
    if (range) {
        if (!(range->first < range->second) || !std::isfinite(range->first) ||
            !std::isfinite(range->second))
            throw py::value_error("range (a, b) needs finite a < b");
        config.range_min = static_cast<float>(range->first);
        config.range_max = static_cast<float>(range->second);
        config.auto_range = false;
    }
    if (!(tolerance >= 0.0) || !std::isfinite(tolerance))
        throw py::value_error("tolerance must be a finite number >= 0 (0 = off)");
    config.tolerance = tolerance;
    config.reference = reference;
    if (threads < 0) throw py::value_error("threads must be >= 0 (0 = all cores)");
    config.threads = threads;
    const Camera cam = camera ? *camera : auto_camera(model.surface, double(width) / height, 45.0);

    auto image = std::make_shared<Image>();
    FrameStats stats;
    {
        py::gil_scoped_release unlocked;
        std::lock_guard<std::mutex> lock(model.mutex);
        if (!model.scene || model.scene_attribute != attribute) {
            model.scene.reset(); // it refers to the model, whose attribute changes now
            model.surface.attribute_name = attribute;
            model.surface.attribute = values ? *values : std::vector<float>{};
            const auto t0 = std::chrono::steady_clock::now();
            model.scene = std::make_unique<Scene>(model.surface);
            model.scene_attribute = attribute;
            stats.scene_s =
                std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
        }
        *image = render(*model.scene, cam, config, &stats.render);
    }
    stats.model = &model.surface;
    stats.width = width;
    stats.height = height;
    stats.mode = config.mode;
    stats.reference = reference;
    stats.threads = threads > 0 ? threads : omp_get_max_threads();
    stats.color_by = attribute;
    stats.camera = cam;

    PyImage out;
    out.image = image;
    out.rgba = view_array(image, image->rgba, {height, width, 4});
    if (image->depth.size() == static_cast<std::size_t>(width) * height)
        out.depth = view_array(image, image->depth, {height, width});
    out.stats = json_loads(stats_json(stats));
    return out;
}

// The preprocessing part of the one stats object (stats_json writes the model's fields first).
py::dict model_stats(const Model& m) {
    FrameStats s;
    s.model = &m.surface;
    py::dict all = json_loads(stats_json(s));
    py::dict out;
    for (const auto& item : all) {
        if (std::string(py::str(item.first)) == "scene_s") break;
        out[item.first] = item.second;
    }
    return out;
}

} // namespace

} // namespace fluidray::python

PYBIND11_MODULE(_core, m) {
    using namespace fluidray;
    using namespace fluidray::python;
    m.doc() = "fluidray's C++ core: preprocess numpy particle arrays, ray trace the surface.";

    static py::exception<Error> error(m, "Error", PyExc_RuntimeError);
    py::register_exception_translator([](std::exception_ptr p) {
        try {
            if (p) std::rethrow_exception(p);
        } catch (const StatusError& e) {
            if (e.status == 1) // FLUIDRAY_ERROR_INVALID_ARGUMENT
                PyErr_SetString(PyExc_ValueError, e.message.c_str());
            else
                error(e.message.c_str());
        } catch (const Error& e) {
            // Bad input is a ValueError, as a Python user expects; the rest is fluidray.Error.
            if (e.code() == ErrorCode::InvalidArgument)
                PyErr_SetString(PyExc_ValueError, e.what());
            else
                error(e.what());
        }
    });

    py::class_<Camera>(m, "Camera", "Pinhole camera: world units, vertical field of view in degrees.")
        .def(py::init([](const Eigen::Vector3d& eye, const Eigen::Vector3d& target,
                         const Eigen::Vector3d& up, double fov) {
                 if (!eye.allFinite() || !target.allFinite() || !up.allFinite())
                     throw py::value_error("eye, target and up must be finite");
                 if ((eye - target).norm() == 0.0) throw py::value_error("eye and target must differ");
                 if (up.norm() == 0.0) throw py::value_error("up must not be zero");
                 if (!(fov > 0.0 && fov < 180.0))
                     throw py::value_error("fov must be between 0 and 180 degrees");
                 return Camera{eye, target, up, fov};
             }),
             py::arg("eye"), py::arg("target"), py::arg("up") = Eigen::Vector3d(0, 1, 0),
             py::arg("fov") = 45.0)
        .def_readwrite("eye", &Camera::eye)
        .def_readwrite("target", &Camera::target)
        .def_readwrite("up", &Camera::up)
        .def_readwrite("fov", &Camera::fov_deg)
        .def_static(
            "auto",
            [](py::object what, double aspect, double fov) {
                if (py::isinstance<Model>(what))
                    return auto_camera(what.cast<const Model&>().surface, aspect, fov);
                const auto b = what.cast<std::pair<Eigen::Vector3d, Eigen::Vector3d>>();
                return Camera::frame(b.first, b.second, aspect, fov);
            },
            py::arg("model_or_bounds"), py::arg("aspect") = 16.0 / 9.0, py::arg("fov") = 45.0,
            "The camera the CLI's --camera auto uses: frames a Model's (or (lo, hi) bounds') box "
            "from the direction (0.8, 0.55, 1), y up, so that all eight corners fit, plus 5 %.")
        .def("__repr__", [](const Camera& c) {
            std::ostringstream s;
            s << "Camera(eye=(" << c.eye.transpose() << "), target=(" << c.target.transpose()
              << "), up=(" << c.up.transpose() << "), fov=" << c.fov_deg << ")";
            return s.str();
        });

    py::class_<PyImage>(m, "Image", "A rendered image; rgba and depth view the C++ buffers.")
        .def_readonly("rgba", &PyImage::rgba, "(H, W, 4) uint8, row 0 at the top")
        .def_readonly("depth", &PyImage::depth,
                      "(H, W) float32: distance from the eye along the ray, inf for misses")
        .def_readonly("stats", &PyImage::stats, "the stats.json object of this frame, as a dict")
        .def_property_readonly("width", [](const PyImage& i) { return i.image->width; })
        .def_property_readonly("height", [](const PyImage& i) { return i.image->height; })
        .def("save", [](const PyImage& i, const std::string& path) { write_image(path, *i.image); },
             py::arg("path"), "Writes the RGBA image (PNG, or what the extension names).")
        .def("save_depth",
             [](const PyImage& i, const std::string& path) { write_depth(path, *i.image); },
             py::arg("path"), "Writes the depth as a one-channel float image (EXR).");

    py::class_<Model, std::shared_ptr<Model>>(m, "Model", "A preprocessed frame (the surface model).")
        .def_property_readonly("stats", &model_stats,
                               "particles, thick_particles, preprocess_s per stage, scaling_fit, ...")
        .def_property_readonly("attributes",
                               [](const Model& mo) {
                                   std::vector<std::string> names;
                                   for (const auto& a : mo.attributes)
                                       names.push_back(a.first);
                                   return names;
                               })
        .def_property_readonly("bounds",
                               [](const Model& mo) {
                                   const AABB b = mo.surface.bounds_all();
                                   return std::make_pair(
                                       Eigen::Vector3d(mo.surface.origin + b.lo.cast<double>()),
                                       Eigen::Vector3d(mo.surface.origin + b.hi.cast<double>()));
                               },
                               "(lo, hi) of every kernel and sphere, world coordinates")
        .def_property_readonly("h_avg", [](const Model& mo) { return mo.surface.h_avg; })
        .def("render", &render_model, py::arg("camera") = py::none(), py::arg("width") = 1920,
             py::arg("height") = 1080, py::arg("mode") = "opaque", py::arg("color_by") = py::none(),
             py::arg("colormap") = "viridis", py::arg("range") = py::none(),
             py::arg("tolerance") = 0.0, py::arg("reference") = false, py::arg("threads") = 0,
             "Ray traces the model (GIL released). camera None = the automatic camera for this "
             "image's aspect (as the CLI's --camera auto).");

    m.def("preprocess", &preprocess_arrays, py::arg("positions"), py::kw_only(), py::arg("h"),
          py::arg("velocities") = py::none(), py::arg("kinds") = py::none(),
          py::arg("attributes") = py::none(), py::arg("iso") = 0.2, py::arg("threads") = 0,
          py::arg("seed") = 1,
          "Builds the surface model from the particle arrays, read in place (GIL released).");

    m.def(
        "_frame_views",
        [](const py::object& positions, const py::object& h, const py::object& velocities,
           const py::object& kinds, const py::object& attributes) {
            const NumpyFrame f = numpy_frame(positions, h, velocities, kinds, attributes);
            py::dict out;
            std::size_t i = 0;
            auto add = [&](const ArrayView& v) {
                if (v.empty()) return;
                out[py::str(f.copied[i].first)] = py::dict(
                    py::arg("data") = reinterpret_cast<std::uintptr_t>(v.data),
                    py::arg("stride") = v.element_stride(),
                    py::arg("type") = name_of(v.type), py::arg("copied") = f.copied[i].second);
                ++i;
            };
            add(f.frame.position);
            add(f.frame.smoothing_length);
            add(f.frame.velocity);
            add(f.frame.kind);
            for (const NamedArray& a : f.frame.attributes)
                add(a.view);
            return out;
        },
        py::arg("positions"), py::arg("h"), py::arg("velocities") = py::none(),
        py::arg("kinds") = py::none(), py::arg("attributes") = py::none(),
        "Test hook: the views preprocess() would hand the library (address, stride, type, copied).");

    m.def("read_particles", &read_particles_py, py::arg("path"),
          "Reads a particle file (.vtk, .ply, .csv) as fluidray-render does: a dict with "
          "positions, velocities, h, kinds (None when absent) and attributes (every array by its "
          "file name, vectors by magnitude), numpy views of the reader's float64 arrays.");

    bind_insitu(m);
}
