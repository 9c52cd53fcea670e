// The in-situ engine: checks -> distribution -> model -> scene -> sort-first render ->
// publish. Every step that can fail on one rank runs under all_or_none, so all ranks fail it
// together with the first failing rank's error.
#include "core/timing.hpp"
#include "fluidray/error.hpp"
#include "fluidray/insitu.hpp"
#include "fluidray/names.hpp"
#include "fluidray/preprocess.hpp"
#include "fluidray/stats.hpp"
#include "insitu/publish.hpp"
#include "parallel/communicator.hpp"
#include "parallel/distributed.hpp"
#include "parallel/mpi_util.hpp"
#include "parallel/preprocess_mpi.hpp"

namespace fluidray {

namespace {

// The model of a frame without particles on any rank: nothing but the stage list, so that the
// image is the background (and the static triangles).
SurfaceModel empty_model(const std::string& attribute) {
    SurfaceModel m;
    m.attribute_name = attribute;
    return m;
}

// What the stats call the path that ran: "local" with one rank, else the distribution's name.
const char* distribution_label(bool parallel, bool halo) {
    return !parallel ? "local" : name_of(halo ? Distribution::Halo : Distribution::Gather);
}

} // namespace

struct InSituEngine::Impl {
    Communicator comm;
    std::unique_ptr<SurfaceModel> model;
    std::unique_ptr<Scene> scene; // built from *model and the meshes of scene_revision
    uint64_t scene_revision = 0;
    double scene_s = 0.0;
    Image image; // rank 0
    bool has_image = false;
    EngineCounters counters;
    FrameSink sink;
    FrameStats::InSitu last_frame; // the in-situ fields of the last executed frame

    // The model of this frame on every rank, in the distribution the settings ask for.
    std::unique_ptr<SurfaceModel> build_model(const FrameInput& in, const EngineSettings& s,
                                              FrameStats::InSitu& out);
    // Renders the model with `view` (scene rebuilt when the meshes changed); fills stats.
    void render(const ViewSettings& view, const EngineSettings& s, FrameStats& stats);
    // Rank 0: files into out_dir (when `files`) and the sink.
    void publish(const FrameStats& stats, const EngineSettings& s, bool files, bool rerender);
};

InSituEngine::InSituEngine(int fortran_comm) : impl_(std::make_unique<Impl>()) {
    impl_->comm = Communicator::from_fortran(fortran_comm);
    impl_->counters.rank = impl_->comm.rank;
    impl_->counters.size = impl_->comm.size;
}

InSituEngine::~InSituEngine() = default;

void InSituEngine::set_sink(FrameSink sink) {
    impl_->sink = std::move(sink);
}

const Image* InSituEngine::image() const {
    return impl_->comm.rank == 0 && impl_->has_image ? &impl_->image : nullptr;
}

EngineCounters InSituEngine::counters() const {
    return impl_->counters;
}

std::unique_ptr<SurfaceModel> InSituEngine::Impl::build_model(const FrameInput& in,
                                                              const EngineSettings& s,
                                                              FrameStats::InSitu& out) {
    const ParticleFrame& local = in.particles;
    PreprocessConfig pc;
    pc.threads = comm.threads(s.threads);
    pc.attribute = s.view.color_by;
    pc.validated = true; // execute() checked the frame on every rank
    uint64_t total = local.count;
    if (comm.parallel()) {
        const uint64_t mine = local.count;
        detail::check_mpi(MPI_Allreduce(&mine, &total, 1, MPI_UINT64_T, MPI_SUM, comm.comm),
                          "MPI_Allreduce of the particle count");
    }
    const bool halo = comm.parallel() && s.distribution != Distribution::Gather;
    out.distribution = distribution_label(comm.parallel(), halo);
    std::unique_ptr<SurfaceModel> m;
    if (total == 0) {
        m = std::make_unique<SurfaceModel>(empty_model(pc.attribute));
    } else if (!comm.parallel()) {
        // One rank: the solver's memory as it is (zero copy, ghosts and neighbour lists used).
        all_or_none(comm, [&] { m = std::make_unique<SurfaceModel>(preprocess(local, pc)); });
    } else if (halo) {
        DistributedPreprocessStats ds;
        all_or_none(comm, [&] {
            m = std::make_unique<SurfaceModel>(preprocess_distributed(local, pc, comm, &ds));
        });
        out.gather_particles_s = ds.halo_s + ds.gather_s;
        out.halo_particles = ds.halo_particles;
    } else {
        GatheredFrame gathered;
        all_or_none(comm, [&] { gathered = gather_frame(local, pc.attribute, comm); });
        out.gather_particles_s = gathered.gather_s;
        const ParticleFrame full = gathered.frame();
        all_or_none(comm, [&] { m = std::make_unique<SurfaceModel>(preprocess(full, pc)); });
    }
    m->stats.particles = static_cast<std::size_t>(total);
    return m;
}

void InSituEngine::Impl::render(const ViewSettings& view, const EngineSettings& s,
                                FrameStats& stats) {
    all_or_none(comm, [&] {
        if (!scene || scene_revision != s.meshes_revision) {
            Stopwatch watch;
            scene.reset();
            scene = std::make_unique<Scene>(*model, s.meshes);
            scene_revision = s.meshes_revision;
            scene_s = watch.seconds();
        }
    });
    RenderConfig rc;
    rc.width = view.width;
    rc.height = view.height;
    rc.mode = view.mode;
    rc.colour_map = !view.color_by.empty() && !model->attribute.empty();
    rc.colormap = view.colormap;
    rc.auto_range = view.auto_range;
    rc.range_min = static_cast<float>(view.range_min);
    rc.range_max = static_cast<float>(view.range_max);
    rc.threads = comm.threads(s.threads);
    // The automatic camera frames the model with the configured field of view; an empty
    // model keeps the explicit camera's position with that field of view.
    Camera camera = view.camera;
    if (view.camera_auto) {
        camera.fov_deg = view.auto_fov_deg;
        const AABB b = model->bounds_all();
        if (!b.empty())
            camera = Camera::frame(model->origin + b.lo.cast<double>(),
                                   model->origin + b.hi.cast<double>(),
                                   static_cast<double>(rc.width) / rc.height, view.auto_fov_deg);
    }
    DistributedRenderStats rs;
    Image img;
    all_or_none(comm, [&] { img = render_distributed(*scene, camera, rc, comm, &rs); });
    if (comm.rank == 0) {
        image = std::move(img);
        has_image = true;
    }
    ++counters.frames_rendered;
    counters.render_s = rs.render.render_s;
    stats.model = model.get();
    stats.render = rs.render;
    stats.scene_s = scene_s;
    stats.width = view.width;
    stats.height = view.height;
    stats.mode = view.mode;
    stats.threads = rc.threads;
    stats.color_by = view.color_by;
    stats.camera = camera;
    stats.in_situ->gather_pixels_s = rs.gather_s;
}

void InSituEngine::Impl::publish(const FrameStats& stats, const EngineSettings& s, bool files,
                                 bool rerender) {
    if (comm.rank != 0) return;
    FrameStats written = stats;
    if (files) write_frame_files(s, image, written);
    if (sink) {
        const std::string json = stats_json(written);
        PublishedFrame p;
        p.step = written.in_situ->step;
        p.time = written.in_situ->time;
        p.rerender = rerender;
        p.image = &image;
        p.stats_json = &json;
        sink(p);
    }
}

void InSituEngine::execute(const FrameSource& source, const EngineSettings& s) {
    Impl& e = *impl_;
    // 1. The frame's shape (made by the source) and data, checked once; all ranks agree.
    FrameInput in;
    bool skipped = false;
    all_or_none(e.comm, [&] {
        in = source();
        skipped = in.step % s.every != 0;
        if (skipped) return; // shape checks only on skipped steps
        ValidateOptions checks;
        checks.color_by = s.view.color_by;
        checks.array_prefix = in.array_prefix;
        validate(in.particles, checks);
    });
    auto record_call = [&] {
        EngineCounters& c = e.counters;
        ++c.execute_calls;
        c.last_step = in.step;
        c.last_time = in.time;
        c.last_owned = static_cast<int64_t>(in.particles.count);
        c.last_ghosts = static_cast<int64_t>(in.particles.ghost_count);
    };
    if (skipped) {
        record_call();
        return;
    }
    // Nobody looks and nothing is written: the frame is checked, nothing else.
    if (!s.writes_images() && !s.writes_stats() && !s.keep_image && !e.sink) {
        record_call();
        ++e.counters.frames_processed;
        return;
    }

    // 2. The model, in the distribution the settings ask for.
    FrameStats stats;
    stats.in_situ = FrameStats::InSitu{}; // clang rejects emplace() here (nested NSDMI)
    stats.in_situ->step = in.step;
    stats.in_situ->time = in.time;
    stats.in_situ->solver_step_s = in.solver_step_s;
    stats.in_situ->ranks = e.comm.size;
    std::unique_ptr<SurfaceModel> model = e.build_model(in, s, *stats.in_situ);
    e.scene.reset();
    e.model = std::move(model);
    e.counters.preprocess_s = e.model->stats.total_s;
    e.counters.thick_particles = static_cast<int64_t>(e.model->thick_count());
    e.counters.last_particles = static_cast<int64_t>(e.model->stats.particles);

    // 3. Render, then publish on rank 0 (every rank learns whether writing failed).
    e.render(s.view, s, stats);
    e.counters.gather_s = stats.in_situ->gather_particles_s + stats.in_situ->gather_pixels_s;
    e.last_frame = *stats.in_situ;
    all_or_none(e.comm, [&] { e.publish(stats, s, true, false); });
    record_call();
    ++e.counters.frames_processed;
}

void InSituEngine::render_again(const ViewSettings& view, const EngineSettings& s) {
    Impl& e = *impl_;
    if (!e.model)
        throw Error(Stage::Adaptor, ErrorCode::InvalidOperation,
                    "no model yet: no frame has been rendered (is any output or keep_image set?)");
    FrameStats stats;
    stats.in_situ = e.last_frame;
    e.render(view, s, stats);
    all_or_none(e.comm, [&] { e.publish(stats, s, false, true); });
}

} // namespace fluidray
