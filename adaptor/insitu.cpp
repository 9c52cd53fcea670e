// The in-situ backend of libfluidray: checked views of the solver's arrays -> preprocess ->
// Scene -> distributed render -> PNG and stats line on rank 0. No logic of its own beyond
// deciding which stages a call needs; every failure is agreed on by all ranks.
#include "backend.hpp"
#include "fluidray/io.hpp"
#include "fluidray/preprocess.hpp"
#include "fluidray/render.hpp"
#include "parallel/communicator.hpp"
#include "parallel/distributed.hpp"
#include "parallel/preprocess_mpi.hpp"
#include "stats_line.hpp"
#include "views.hpp"
#include <cstdio>
#include <filesystem>
#include <memory>
#include <system_error>

namespace fluidray::detail {

namespace {

class InSituBackend final : public Backend {
  public:
    explicit InSituBackend(const Settings& settings)
        : settings_(settings), comm_(Communicator::from_fortran(settings.comm)) {
        info_.last_step = -1;
        info_.rank = comm_.rank;
        info_.size = comm_.size;
    }

    ~InSituBackend() override {
        // The scene refers to the model: release it first.
        scene_.reset();
        model_.reset();
    }

    void execute(const fluidray_frame& frame) override;
    void render_again() override;
    void image(const uint8_t** rgba, int32_t* width, int32_t* height) override;
    void write_image(const std::string& path) override;
    fluidray_info info() const override { return info_; }

  private:
    // Runs fn on every rank; if it fails anywhere, every rank throws the same ApiError.
    template <class F> void collective(F&& fn);
    void build_scene();
    // Renders the current model with the current settings; returns the stats on rank 0.
    DistributedRenderStats render_now();
    void write_outputs(const FrameStats& stats);

    const Settings& settings_;
    Communicator comm_;
    std::unique_ptr<SurfaceModel> model_;
    std::unique_ptr<Scene> scene_; // built from *model_ and settings_.meshes
    uint64_t scene_meshes_revision_ = 0;
    Image image_; // last image, rank 0 only
    bool has_image_ = false;
    fluidray_info info_{};
};

template <class F> void InSituBackend::collective(F&& fn) {
    int code = FLUIDRAY_SUCCESS;
    std::string message;
    bool ok = true;
    try {
        fn();
    } catch (...) {
        ok = false;
        code = current_exception_status(message);
    }
    if (!agree(comm_, ok, code, message))
        throw ApiError(static_cast<fluidray_status>(code), message);
}

void InSituBackend::build_scene() {
    scene_.reset();
    scene_ = std::make_unique<Scene>(*model_, settings_.meshes);
    scene_meshes_revision_ = settings_.meshes_revision;
}

DistributedRenderStats InSituBackend::render_now() {
    DistributedRenderStats stats;
    collective([&] {
        if (!scene_ || scene_meshes_revision_ != settings_.meshes_revision) build_scene();
    });
    RenderConfig rc;
    rc.width = settings_.width;
    rc.height = settings_.height;
    rc.mode = settings_.mode;
    rc.colour_map = !settings_.color_by.empty() && !model_->attribute.empty();
    rc.colormap = settings_.colormap;
    rc.auto_range = settings_.auto_range;
    rc.range_min = static_cast<float>(settings_.range_min);
    rc.range_max = static_cast<float>(settings_.range_max);
    rc.threads = comm_.threads(settings_.threads);
    Camera camera = settings_.camera;
    if (settings_.camera_auto) {
        const AABB b = model_->bounds_all();
        if (!b.empty())
            camera = Camera::frame(
                model_->origin + b.lo.cast<double>(), model_->origin + b.hi.cast<double>(),
                static_cast<double>(rc.width) / rc.height, settings_.camera.fov_deg);
    }
    // render_distributed agrees on render failures itself before its gathers.
    Image img;
    collective([&] { img = render_distributed(*scene_, camera, rc, comm_, &stats); });
    if (comm_.rank == 0) {
        image_ = std::move(img);
        has_image_ = true;
    }
    ++info_.frames_rendered;
    info_.render_s = stats.render.render_s;
    return stats;
}

void InSituBackend::execute(const fluidray_frame& f) {
    const fluidray_frame* frame = &f;
    // Stage 0: the arguments. Shape checks are cheap and done on every call, data checks only
    // on frames that are processed.
    ParticleFrame local;
    bool skipped = false;
    collective([&] {
        if (frame == nullptr) throw ApiError(FLUIDRAY_ERROR_INVALID_ARGUMENT, "frame is NULL");
        skipped = frame->step % settings_.every != 0;
        if (skipped) {
            frame_views(frame);
            return;
        }
        local = checked_frame(frame);
        if (!settings_.color_by.empty() && local.count > 0 &&
            local.find_attribute(settings_.color_by) == nullptr) {
            std::string names;
            for (const NamedArray& a : local.attributes)
                names += (names.empty() ? "'" : ", '") + a.name + "'";
            throw ApiError(FLUIDRAY_ERROR_INVALID_ARGUMENT,
                           "color_by attribute '" + settings_.color_by +
                               "' is not among frame->attributes (" +
                               (names.empty() ? std::string("none given") : names) + ")");
        }
    });
    auto record_call = [&] {
        ++info_.execute_calls;
        info_.last_step = frame->step;
        info_.last_time = frame->time;
        info_.last_owned = frame->owned_count;
        info_.last_ghosts = frame->ghost_count;
    };
    if (skipped) {
        record_call();
        return;
    }
    // Nobody looks and nothing is written: the frame is checked, nothing else.
    if (!settings_.needs_render()) {
        record_call();
        ++info_.frames_processed;
        return;
    }

    // Stage 1 + 2: the surface model of the whole frame on every rank. One rank: the solver's
    // memory as it is (zero copy, ghosts and neighbour lists used). Several ranks: per-rank
    // preprocessing with halos and an all-gather of the model (Distribution::Halo), or the
    // baseline that gathers all particles and preprocesses them everywhere (Distribution::Gather).
    const std::string attribute = settings_.color_by;
    PreprocessConfig pc;
    pc.threads = comm_.threads(settings_.threads);
    pc.attribute = attribute;
    uint64_t total = local.count;
    if (comm_.parallel()) {
        const uint64_t mine = local.count;
        if (MPI_Allreduce(&mine, &total, 1, MPI_UINT64_T, MPI_SUM, comm_.comm) != MPI_SUCCESS)
            throw ApiError(FLUIDRAY_ERROR_MPI, "MPI_Allreduce of the particle count failed");
    }
    if (total == 0)
        throw ApiError(FLUIDRAY_ERROR_INVALID_ARGUMENT,
                       comm_.parallel() ? "frame->owned_count is 0 on every rank: nothing to show"
                                        : "frame->owned_count is 0: nothing to show");
    std::unique_ptr<SurfaceModel> model;
    double gather_particles_s = 0.0;
    DistributedPreprocessStats ds;
    const bool halo = comm_.parallel() && settings_.distribution != Distribution::Gather;
    if (!comm_.parallel()) {
        collective([&] { model = std::make_unique<SurfaceModel>(preprocess(local, pc)); });
    } else if (halo) {
        collective([&] {
            model = std::make_unique<SurfaceModel>(preprocess_distributed(local, pc, comm_, &ds));
        });
        gather_particles_s = ds.halo_s + ds.gather_s;
    } else {
        GatheredFrame gathered;
        collective([&] { gathered = gather_frame(local, attribute, comm_); });
        gather_particles_s = gathered.gather_s;
        const ParticleFrame full = gathered.frame();
        collective([&] { model = std::make_unique<SurfaceModel>(preprocess(full, pc)); });
    }
    scene_.reset();
    model_ = std::move(model);
    info_.preprocess_s = model_->stats.total_s;
    info_.thick_particles = static_cast<int64_t>(model_->thick_count());
    info_.last_particles = static_cast<int64_t>(model_->stats.particles);
    info_.gather_s = gather_particles_s;

    // Stage 3: render, then rank 0 writes.
    const DistributedRenderStats rs = render_now();
    info_.gather_s = gather_particles_s + rs.gather_s;
    FrameStats fs;
    fs.step = frame->step;
    fs.time = frame->time;
    fs.solver_step_s = frame->solver_step_s;
    fs.ranks = comm_.size;
    fs.width = settings_.width;
    fs.height = settings_.height;
    fs.mode = settings_.mode;
    fs.preprocess = &model_->stats;
    fs.render = rs.render;
    fs.gather_particles_s = gather_particles_s;
    fs.distribution = !comm_.parallel() ? "local" : halo ? "halo" : "gather";
    fs.halo_particles = ds.halo_particles;
    fs.gather_pixels_s = rs.gather_s;
    collective([&] { write_outputs(fs); });
    record_call();
    ++info_.frames_processed;
}

void InSituBackend::write_outputs(const FrameStats& stats_in) {
    if (comm_.rank != 0 || settings_.out_dir.empty()) return;
    if (!settings_.write_images && !settings_.write_stats) return;
    namespace fs = std::filesystem;
    FrameStats stats = stats_in;
    const fs::path dir(settings_.out_dir);
    std::error_code ec;
    fs::create_directories(dir, ec);
    if (ec) throw Error(Stage::IO, "cannot create out_dir '" + dir.string() + "': " + ec.message());
    if (settings_.write_images) {
        char name[64];
        std::snprintf(name, sizeof name, "frame_%06lld.png", static_cast<long long>(stats.step));
        // Written under a temporary name first, so a failed write never leaves half a frame.
        const fs::path final_path = dir / name;
        const fs::path tmp_path = dir / (std::string(".") + name + ".part.png");
        fluidray::write_image(tmp_path.string(), image_);
        fs::rename(tmp_path, final_path, ec);
        if (ec) {
            fs::remove(tmp_path, ec);
            throw Error(Stage::IO, "cannot rename the frame to '" + final_path.string() + "'");
        }
        stats.image = name;
    }
    if (settings_.write_stats) append_line((dir / "stats.jsonl").string(), stats_line(stats));
}

void InSituBackend::render_again() {
    if (!model_)
        throw ApiError(FLUIDRAY_ERROR_INVALID_OPERATION,
                       "no model yet: fluidray_execute has not rendered a frame (is any output "
                       "or keep_image set?)");
    render_now();
}

void InSituBackend::image(const uint8_t** rgba, int32_t* width, int32_t* height) {
    if (comm_.rank != 0) return;
    if (!has_image_)
        throw ApiError(FLUIDRAY_ERROR_INVALID_OPERATION,
                       "no image yet: set keep_image or an output, then call fluidray_execute");
    *rgba = image_.rgba.data();
    *width = image_.width;
    *height = image_.height;
}

void InSituBackend::write_image(const std::string& path) {
    if (comm_.rank != 0) return;
    if (!has_image_)
        throw ApiError(FLUIDRAY_ERROR_INVALID_OPERATION, "no image yet to write to '" + path + "'");
    fluidray::write_image(path, image_);
}

} // namespace

std::unique_ptr<Backend> make_backend(const Settings& settings) {
    return std::make_unique<InSituBackend>(settings);
}

bool is_stub_backend() {
    return false;
}

} // namespace fluidray::detail
