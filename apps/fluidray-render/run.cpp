// The offline pipeline: read -> validate -> preprocess -> Scene -> render -> write. Every
// output's path is checked before the work starts; the outputs are written under temporary
// names and renamed together at the end (PendingOutputs), so a failed run leaves none.
#include "fluidray/error.hpp"
#include "fluidray/io.hpp"
#include "fluidray/stats.hpp"
#include "options.hpp"
#include "outputs.hpp"
#include <chrono>
#include <filesystem>
#include <omp.h>
#include <sstream>

namespace fluidray::cli {

namespace {

double seconds_since(std::chrono::steady_clock::time_point t0) {
    return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

void check_folder(const std::string& path) {
    const std::filesystem::path p(path);
    const std::filesystem::path dir = p.has_parent_path() ? p.parent_path() : ".";
    std::error_code ec;
    if (!std::filesystem::is_directory(dir, ec))
        throw RunError(path + ": folder '" + dir.string() + "' does not exist");
    if (std::filesystem::is_directory(p, ec)) throw RunError(path + ": is a directory");
}

// A write into a staged temporary file fails only late (a full disk, a size limit): say
// which output it was, since the library's message names the temporary file.
template <class Write>
void write_output(const char* option, const std::string& path, Write&& write) {
    try {
        write();
    } catch (const Error& e) {
        throw RunError(std::string(option) + " " + path + ": " + e.what());
    }
}

} // namespace

void run(const RenderJob& job) {
    const auto t_start = std::chrono::steady_clock::now();
    if (job.threads > 0) omp_set_num_threads(job.threads);
    const int threads = job.threads > 0 ? job.threads : omp_get_max_threads();

    // Fail before the long part when an output cannot be written.
    try {
        if (!job.out.empty()) check_image_path(job.out);
        if (!job.depth_out.empty()) check_image_path(job.depth_out);
    } catch (const Error& e) {
        throw RunError(e.what());
    }
    if (!job.stats.empty()) check_folder(job.stats);
    PendingOutputs outputs;
    const std::string out_temp = job.out.empty() ? "" : outputs.stage(job.out);
    const std::string depth_temp = job.depth_out.empty() ? "" : outputs.stage(job.depth_out);
    const std::string stats_temp = job.stats.empty() ? "" : outputs.stage(job.stats);

    // Read and validate.
    auto t0 = std::chrono::steady_clock::now();
    ParticleData data = read_particles(job.input);
    const double read_s = seconds_since(t0);
    if (data.count() == 0) throw RunError("empty frame: " + job.input + " has no particles");
    if (job.constant_h > 0.0) {
        data.smoothing_length.clear(); // the command line wins over the file
    } else if (data.smoothing_length.empty()) {
        throw RunError(job.input +
                       " has no smoothing length array (h, smoothing_length, hsml): give --h H or "
                       "--particle-radius R");
    }
    const ParticleFrame frame = data.frame(job.constant_h);
    try {
        validate(frame);
    } catch (const Error& e) {
        throw RunError(std::string(e.what()) + " (in " + job.input + ")");
    }
    if (!job.color_by.empty() && frame.find_attribute(job.color_by) == nullptr) {
        std::string names;
        for (const auto& a : frame.attributes)
            names += (names.empty() ? "" : ", ") + a.name;
        throw RunError("unknown --color-by '" + job.color_by + "': " + job.input +
                       (names.empty() ? " has no attributes" : " has " + names));
    }
    std::vector<TriangleMesh> meshes;
    for (const std::string& obj : job.obj)
        meshes.push_back(read_obj(obj));

    // Preprocess, scene, camera.
    const SurfaceModel model = preprocess(frame, job.preprocess);
    t0 = std::chrono::steady_clock::now();
    const Scene scene(model, meshes);
    const double scene_s = seconds_since(t0);
    const AABB b = model.bounds_all();
    if (b.empty()) throw RunError("the surface model of " + job.input + " is empty");
    const Eigen::Vector3d lo = model.origin + b.lo.cast<double>();
    const Eigen::Vector3d hi = model.origin + b.hi.cast<double>();
    const double aspect = double(job.render.width) / double(job.render.height);
    Camera camera;
    if (job.eye) {
        camera.eye = *job.eye;
        camera.target = job.target ? *job.target : Eigen::Vector3d(0.5 * (lo + hi));
        camera.up = job.up ? *job.up : Eigen::Vector3d(0, 1, 0);
        camera.fov_deg = job.fov_deg;
        if ((camera.target - camera.eye).norm() == 0.0)
            throw RunError("--eye is the centre of the fluid: give --target");
    } else {
        camera = Camera::frame(lo, hi, aspect, job.fov_deg);
    }

    // Render.
    RenderStats rs;
    const Image image = render(scene, camera, job.render, &rs);
    if (!job.depth_out.empty() && image.depth.size() != image.rgba.size() / 4)
        throw RunError("the renderer returned no depth for --depth-out");

    // Write: images first, stats last (they describe the written images); nothing appears
    // under its final name before every output has been written.
    t0 = std::chrono::steady_clock::now();
    if (!job.out.empty())
        write_output("--out", job.out, [&] { write_image(out_temp, image); });
    if (!job.depth_out.empty())
        write_output("--depth-out", job.depth_out, [&] { write_depth(depth_temp, image); });
    const double write_s = seconds_since(t0);

    if (!job.stats.empty()) {
        // The one stats writer (include/fluidray/stats.hpp), shared with the in-situ line.
        FrameStats fs;
        fs.model = &model;
        fs.render = rs;
        fs.scene_s = scene_s;
        fs.width = job.render.width;
        fs.height = job.render.height;
        fs.mode = job.render.mode;
        fs.reference = job.render.reference;
        fs.threads = threads;
        fs.color_by = job.color_by;
        fs.camera = camera;
        fs.offline = FrameStats::Offline{job.input, job.out, job.depth_out, read_s, write_s,
                                         seconds_since(t_start)};
        write_output("--stats", job.stats,
                     [&] { write_text(stats_temp, stats_json(fs, 2) + "\n"); });
    }
    outputs.commit();
}

} // namespace fluidray::cli
