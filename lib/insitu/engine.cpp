// The in-situ engine: checks -> distribution -> model -> scene -> sort-first render ->
// publish. Every step that can fail on one rank runs under all_or_none, so all ranks fail it
// together with the first failing rank's error.
//
// Threads. execute() runs on the solver's thread. In synchronous mode the whole frame runs
// there; in asynchronous mode the solver's thread checks and copies the frame and a worker
// thread per rank builds and renders it (all collectives of a frame on `comm`, the solver
// thread's own agreements on `ctrl`, so the two never share a communicator). On rank 0 a live
// view adds a re-render thread that renders the newest model locally: every distribution
// leaves the whole model on every rank, so it needs no other rank. Models and scenes are
// immutable once built and shared through Snapshot, so a re-render never waits for a frame.
#include "core/timing.hpp"
#include "fluidray/error.hpp"
#include "fluidray/insitu.hpp"
#include "fluidray/names.hpp"
#include "fluidray/preprocess.hpp"
#include "fluidray/stats.hpp"
#include "insitu/frame_copy.hpp"
#include "insitu/publish.hpp"
#include "io/tokens.hpp"
#include "parallel/communicator.hpp"
#include "parallel/distributed.hpp"
#include "parallel/mpi_util.hpp"
#include "parallel/preprocess_mpi.hpp"
#include <algorithm>
#include <atomic>
#include <condition_variable>
#include <cstring>
#include <mutex>
#include <optional>
#include <thread>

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

// One attribute of a frame per thick particle of its model (indexed like model.centre).
struct KeptAttribute {
    std::string name;
    std::vector<float> values;
};
using KeptAttributes = std::vector<KeptAttribute>;

// A model with the scene built from it: immutable, shared by frames and re-renders.
struct Snapshot {
    std::shared_ptr<const SurfaceModel> model;
    std::shared_ptr<const Scene> scene;
    uint64_t meshes_revision = 0;
    FrameStats::InSitu frame; // the in-situ fields of the frame it came from
    uint64_t generation = 0;  // of the frame; re-renders of an older one are not published
    // Rank 0 with a live view, one rank: every attribute the solver passed with the frame, so
    // that a steered color_by re-renders coloured at once (keep_attributes).
    std::shared_ptr<const KeptAttributes> attributes;
};

// Every attribute of `frame` (the frame `model` was built from) per thick particle, the
// model's own included. Several ranks keep none: their model was gathered with its one
// attribute, and the frame's rows are this rank's only.
std::shared_ptr<const KeptAttributes> keep_attributes(const SurfaceModel& model,
                                                      const ParticleFrame& frame) {
    auto kept = std::make_shared<KeptAttributes>();
    SurfaceModel scratch; // attach_attribute needs the source rows only
    scratch.source_index = model.source_index;
    for (const NamedArray& a : frame.attributes) {
        if (a.view.empty() && !scratch.source_index.empty()) continue;
        attach_attribute(scratch, frame, a.name);
        kept->push_back({a.name, std::move(scratch.attribute)});
    }
    return kept;
}

// The camera a view renders with: the explicit one, or the model's bounds framed.
Camera camera_for(const ViewSettings& view, const SurfaceModel& model) {
    Camera camera = view.camera;
    if (!view.camera_auto) return camera;
    camera.fov_deg = view.auto_fov_deg;
    const AABB b = model.bounds_all();
    if (!b.empty()) // an empty model keeps the explicit camera's position
        camera = Camera::frame(model.origin + b.lo.cast<double>(),
                               model.origin + b.hi.cast<double>(),
                               static_cast<double>(view.width) / view.height, view.auto_fov_deg);
    return camera;
}

RenderConfig render_config(const ViewSettings& view, const SurfaceModel& model, int threads,
                           double tolerance) {
    RenderConfig rc;
    rc.tolerance = tolerance;
    rc.width = view.width;
    rc.height = view.height;
    rc.mode = view.mode;
    // The model carries one attribute: another name renders uncoloured (a re-render first
    // swaps in a kept attribute: Impl::coloured; with several ranks none is kept, and the
    // next frame brings it).
    rc.colour_map = !view.color_by.empty() && !model.attribute.empty() &&
                    detail::iequals(view.color_by, model.attribute_name);
    rc.colormap = view.colormap;
    rc.auto_range = view.auto_range;
    rc.range_min = static_cast<float>(view.range_min);
    rc.range_max = static_cast<float>(view.range_max);
    rc.threads = threads;
    return rc;
}

// Rank 0's choice of view for a frame, as broadcast to every rank.
struct ViewWire {
    int32_t watched, width, height, mode, colormap, auto_range, camera_auto, reserved;
    double range_min, range_max, auto_fov_deg, iso, eye[3], target[3], up[3], fov_deg;
    uint64_t tag;
    char color_by[256];
};

ViewWire to_wire(const LiveView::Choice& c) {
    ViewWire w{};
    const ViewSettings& v = c.view;
    w.watched = c.watched;
    w.width = v.width;
    w.height = v.height;
    w.mode = static_cast<int32_t>(v.mode);
    w.colormap = static_cast<int32_t>(v.colormap);
    w.auto_range = v.auto_range;
    w.camera_auto = v.camera_auto;
    w.range_min = v.range_min;
    w.range_max = v.range_max;
    w.auto_fov_deg = v.auto_fov_deg;
    w.iso = c.iso;
    for (int k = 0; k < 3; ++k) {
        w.eye[k] = v.camera.eye[k];
        w.target[k] = v.camera.target[k];
        w.up[k] = v.camera.up[k];
    }
    w.fov_deg = v.camera.fov_deg;
    w.tag = c.tag;
    std::strncpy(w.color_by, v.color_by.c_str(), sizeof w.color_by - 1);
    return w;
}

LiveView::Choice from_wire(const ViewWire& w) {
    LiveView::Choice c;
    ViewSettings& v = c.view;
    c.watched = w.watched != 0;
    v.width = w.width;
    v.height = w.height;
    v.mode = static_cast<RenderMode>(w.mode);
    v.colormap = static_cast<Colormap>(w.colormap);
    v.auto_range = w.auto_range != 0;
    v.camera_auto = w.camera_auto != 0;
    v.range_min = w.range_min;
    v.range_max = w.range_max;
    v.auto_fov_deg = w.auto_fov_deg;
    c.iso = w.iso;
    for (int k = 0; k < 3; ++k) {
        v.camera.eye[k] = w.eye[k];
        v.camera.target[k] = w.target[k];
        v.camera.up[k] = w.up[k];
    }
    v.camera.fov_deg = w.fov_deg;
    c.tag = w.tag;
    v.color_by.assign(w.color_by, strnlen(w.color_by, sizeof w.color_by));
    return c;
}

// One frame to build: its numbers, its particles (the solver's views, or a copy) and the
// settings it runs with (the live view's, when watched).
struct Job {
    int64_t step = 0;
    double time = 0.0;
    double solver_step_s = -1.0;
    ParticleFrame particles;
    std::unique_ptr<FrameCopy> copy; // async: what `particles` views
    EngineSettings settings;
    uint64_t tag = 0;
    double started = 0.0;   // Stopwatch::now_s() when the solver called execute()
    double blocked_s = 0.0; // async: the solver's wait, known when the job starts
};

} // namespace

struct InSituEngine::Impl {
    Communicator comm; // every collective of a frame
    Communicator ctrl; // async with MPI: the solver thread's agreements
    bool async = false;

    // Outputs: held while the sink or the live view is called (never by the solver's thread,
    // which reads the atomics). Taken before `mutex` when both are needed.
    std::mutex publish_mutex;
    FrameSink sink;
    LiveView* live = nullptr;
    std::atomic<bool> has_sink{false};
    std::atomic<LiveView*> live_view{nullptr};

    mutable std::mutex mutex; // guards everything below up to the worker's state; never held
                              // while calling out
    std::shared_ptr<const Snapshot> snapshot;
    uint64_t generation = 0;
    Image image; // rank 0
    bool has_image = false;
    EngineCounters counters;
    int reduced_scale = 2;
    int render_threads = 1; // of the last frame, for re-renders
    double render_tolerance = 0.0;

    // Async worker: one job at a time.
    std::thread worker;
    std::condition_variable worker_cv;
    std::optional<Job> pending;
    bool busy = false, quit = false;
    std::optional<Error> background_error;

    std::thread rerenderer;
    std::atomic<bool> rerender_quit{false};
    // Re-render thread: the newest snapshot coloured by another kept attribute, and the meshes
    // its scene is built with (rank 0, copied when their revision changes).
    std::shared_ptr<const Snapshot> recoloured;
    std::shared_ptr<const std::vector<TriangleMesh>> meshes;
    uint64_t meshes_revision = 0;

    const Communicator& solver_comm() const { return async && ctrl.mpi ? ctrl : comm; }
    std::shared_ptr<const Snapshot> current() const {
        std::lock_guard<std::mutex> lock(mutex);
        return snapshot;
    }

    // Builds, renders and publishes one frame; collective over comm.
    void run(Job& job);
    std::unique_ptr<SurfaceModel> build_model(const Job& job, FrameStats::InSitu& out);
    // Renders `snap` with `view` on every rank, rebuilding its scene when the meshes changed
    // (the new snapshot replaces the current one); fills stats; rank 0 keeps the image.
    void render(std::shared_ptr<const Snapshot> snap, const ViewSettings& view,
                const EngineSettings& s, FrameStats& stats);
    // Rank 0: files into out_dir (when `files`), the sink and the live view.
    void publish(const FrameStats& stats, const EngineSettings& s, bool files, bool rerender,
                 uint64_t tag);
    void worker_loop();
    void rerender_loop(LiveView* view_source);
    // `snap`, or a copy coloured by `color_by` when the model carries another attribute and
    // `color_by` was kept (its scene is built here, once per frame and attribute).
    std::shared_ptr<const Snapshot> coloured(const std::shared_ptr<const Snapshot>& snap,
                                             const std::string& color_by);
    void stop_rerenderer();
    // Async: waits until this rank's worker is idle, then returns its error (cleared).
    std::optional<Error> drain();
};

InSituEngine::InSituEngine(int fortran_comm, bool async) : impl_(std::make_unique<Impl>()) {
    Impl& e = *impl_;
    e.comm = Communicator::from_fortran(fortran_comm);
    e.async = async;
    e.counters.rank = e.comm.rank;
    e.counters.size = e.comm.size;
    e.counters.async = async;
    if (!async) return;
    if (e.comm.mpi) {
        int provided = MPI_THREAD_SINGLE;
        detail::check_mpi(MPI_Query_thread(&provided), "MPI_Query_thread");
        if (e.comm.size > 1 && provided < MPI_THREAD_MULTIPLE)
            throw Error(Stage::Parallel, ErrorCode::MPI,
                        "asynchronous mode with " + std::to_string(e.comm.size) +
                            " ranks needs MPI initialised with MPI_Init_thread(..., "
                            "MPI_THREAD_MULTIPLE, ...): the frames run on a thread of their own");
        e.ctrl = Communicator::from_fortran(fortran_comm);
    }
    e.worker = std::thread([&e] { e.worker_loop(); });
}

InSituEngine::~InSituEngine() {
    Impl& e = *impl_;
    e.stop_rerenderer();
    if (e.worker.joinable()) {
        {
            std::lock_guard<std::mutex> lock(e.mutex);
            e.quit = true;
        }
        e.worker_cv.notify_all();
        e.worker.join();
    }
}

void InSituEngine::set_sink(FrameSink sink) {
    std::lock_guard<std::mutex> lock(impl_->publish_mutex);
    impl_->has_sink = static_cast<bool>(sink);
    impl_->sink = std::move(sink);
}

void InSituEngine::set_live(LiveView* live, int reduced_scale) {
    Impl& e = *impl_;
    if (e.comm.rank != 0) return;
    e.stop_rerenderer();
    {
        std::lock_guard<std::mutex> lock(e.publish_mutex);
        e.live = live;
        e.live_view = live;
    }
    {
        std::lock_guard<std::mutex> lock(e.mutex);
        e.reduced_scale = std::max(1, reduced_scale);
    }
    if (!live) return;
    e.rerender_quit = false;
    e.rerenderer = std::thread([&e, live] { e.rerender_loop(live); });
}

const Image* InSituEngine::image() const {
    std::lock_guard<std::mutex> lock(impl_->mutex);
    return impl_->comm.rank == 0 && impl_->has_image ? &impl_->image : nullptr;
}

EngineCounters InSituEngine::counters() const {
    std::lock_guard<std::mutex> lock(impl_->mutex);
    return impl_->counters;
}

std::unique_ptr<SurfaceModel> InSituEngine::Impl::build_model(const Job& job,
                                                              FrameStats::InSitu& out) {
    const ParticleFrame& local = job.particles;
    const EngineSettings& s = job.settings;
    PreprocessConfig pc;
    pc.threads = comm.threads(s.threads);
    pc.attribute = s.view.color_by;
    pc.iso = s.iso;
    pc.validated = true; // execute() checked the frame on every rank
    uint64_t total = local.count;
    if (comm.parallel()) {
        const uint64_t mine = local.count;
        detail::check_mpi(MPI_Allreduce(&mine, &total, 1, MPI_UINT64_T, MPI_SUM, comm.comm),
                          "MPI_Allreduce of the particle count");
    }
    // Auto: frames too small to gain from several ranks are preprocessed at rank 0.
    const bool root = s.distribution == Distribution::Auto && small_frame(total, comm);
    const bool halo = comm.parallel() && !root && s.distribution != Distribution::Gather;
    out.distribution = root ? "root" : distribution_label(comm.parallel(), halo);
    std::unique_ptr<SurfaceModel> m;
    if (total == 0) {
        m = std::make_unique<SurfaceModel>(empty_model(pc.attribute));
    } else if (!comm.parallel()) {
        // One rank: the solver's memory as it is (zero copy, neighbour lists used); its ghosts
        // are periodic images, left out as several ranks leave them out.
        all_or_none(comm,
                    [&] { m = std::make_unique<SurfaceModel>(preprocess_one_rank(local, pc)); });
    } else if (root) {
        all_or_none(comm, [&] {
            m = std::make_unique<SurfaceModel>(
                preprocess_at_root(local, pc, comm, &out.gather_particles_s));
        });
    } else if (halo) {
        DistributedPreprocessStats ds;
        all_or_none(comm, [&] {
            m = std::make_unique<SurfaceModel>(preprocess_distributed(local, pc, comm, &ds));
        });
        out.gather_particles_s = ds.halo_s + ds.gather_s;
        out.halo_particles = ds.halo_particles;
        out.solver_ghosts = ds.solver_ghosts;
        out.solver_rows = ds.solver_rows;
        out.particle_bytes = ds.particle_bytes;
        out.index_bytes = ds.index_bytes;
        out.refresh_bytes = ds.refresh_bytes;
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

void InSituEngine::Impl::render(std::shared_ptr<const Snapshot> snap, const ViewSettings& view,
                                const EngineSettings& s, FrameStats& stats) {
    all_or_none(comm, [&] {
        if (comm.rank == 0 && live_view.load()) {
            std::lock_guard<std::mutex> lock(mutex); // for coloured(): copied once a revision
            if (!meshes || meshes_revision != s.meshes_revision) {
                meshes = std::make_shared<const std::vector<TriangleMesh>>(s.meshes);
                meshes_revision = s.meshes_revision;
            }
        }
        if (snap->scene && snap->meshes_revision == s.meshes_revision) return;
        Stopwatch watch;
        auto next = std::make_shared<Snapshot>(*snap);
        next->scene = std::make_shared<const Scene>(*next->model, s.meshes);
        next->meshes_revision = s.meshes_revision;
        stats.scene_s = watch.seconds();
        snap = next;
        std::lock_guard<std::mutex> lock(mutex);
        if (!snapshot || snapshot->generation <= next->generation) snapshot = next;
    });
    const SurfaceModel& model = *snap->model;
    const RenderConfig rc = render_config(view, model, comm.threads(s.threads), s.tolerance);
    const Camera camera = camera_for(view, model);
    DistributedRenderStats rs;
    Image img;
    all_or_none(comm, [&] { img = render_distributed(*snap->scene, camera, rc, comm, &rs); });
    {
        std::lock_guard<std::mutex> lock(mutex);
        if (comm.rank == 0) {
            image = std::move(img);
            has_image = true;
        }
        ++counters.frames_rendered;
        counters.render_s = rs.render.render_s;
        render_threads = rc.threads;
        render_tolerance = rc.tolerance;
    }
    stats.model = &model;
    stats.render = rs.render;
    stats.width = view.width;
    stats.height = view.height;
    stats.mode = view.mode;
    stats.threads = rc.threads;
    stats.color_by = view.color_by;
    stats.camera = camera;
    stats.in_situ->gather_pixels_s = rs.gather_s;
}

void InSituEngine::Impl::publish(const FrameStats& stats, const EngineSettings& s, bool files,
                                 bool rerender, uint64_t tag) {
    if (comm.rank != 0) return;
    FrameStats written = stats;
    // `image` changes only on this thread (under the mutex, for image()), so reading it here
    // needs no lock.
    if (files) write_frame_files(s, image, written);
    std::lock_guard<std::mutex> lock(publish_mutex);
    if (!sink && !live) return;
    const std::string json = stats_json(written);
    PublishedFrame p;
    p.step = written.in_situ->step;
    p.time = written.in_situ->time;
    p.rerender = rerender;
    p.view_tag = tag;
    p.image = &image;
    p.stats_json = &json;
    if (sink) sink(p);
    if (live) {
        live->publish(p);
        std::lock_guard<std::mutex> counting(mutex);
        ++counters.frames_published;
    }
}

void InSituEngine::Impl::run(Job& job) {
    const EngineSettings& s = job.settings;
    FrameStats stats;
    stats.in_situ = FrameStats::InSitu{}; // clang rejects emplace() here (nested NSDMI)
    stats.in_situ->step = job.step;
    stats.in_situ->time = job.time;
    stats.in_situ->solver_step_s = job.solver_step_s;
    stats.in_situ->ranks = comm.size;
    stats.in_situ->async = async;
    auto snap = std::make_shared<Snapshot>();
    snap->model = build_model(job, *stats.in_situ);
    if (!comm.parallel() && live_view.load())
        snap->attributes = keep_attributes(*snap->model, job.particles);
    {
        std::lock_guard<std::mutex> lock(mutex);
        snap->generation = ++generation;
        counters.preprocess_s = snap->model->stats.total_s;
        counters.thick_particles = static_cast<int64_t>(snap->model->thick_count());
        counters.last_particles = static_cast<int64_t>(snap->model->stats.particles);
    }
    snap->frame = *stats.in_situ;
    render(snap, s.view, s, stats);
    {
        std::lock_guard<std::mutex> lock(mutex);
        counters.gather_s =
            stats.in_situ->gather_particles_s + stats.in_situ->gather_pixels_s;
    }
    // Synchronous: the solver has been waiting since execute() began (up to the stats line).
    stats.in_situ->blocked_s = async ? job.blocked_s : Stopwatch::now_s() - job.started;
    all_or_none(comm, [&] { publish(stats, s, true, false, job.tag); });
}

void InSituEngine::Impl::worker_loop() {
    for (;;) {
        Job job;
        {
            std::unique_lock<std::mutex> lock(mutex);
            worker_cv.wait(lock, [&] { return quit || pending; });
            if (!pending) return; // quit with nothing left
            job = std::move(*pending);
            pending.reset();
        }
        std::optional<Error> failure;
        const std::string prefix = "step " + std::to_string(job.step) + " (background): ";
        try {
            run(job);
        } catch (const Error& e) {
            failure = Error(e.stage(), e.code(), prefix + e.message(), e.rank());
        } catch (const std::bad_alloc&) {
            failure = Error(Stage::Adaptor, ErrorCode::OutOfMemory, prefix + "out of memory");
        } catch (const std::exception& e) {
            failure = Error(Stage::Adaptor, ErrorCode::Unknown, prefix + e.what());
        }
        {
            std::lock_guard<std::mutex> lock(mutex);
            if (failure) background_error = std::move(failure);
            busy = false;
        }
        worker_cv.notify_all();
    }
}

std::optional<Error> InSituEngine::Impl::drain() {
    std::unique_lock<std::mutex> lock(mutex);
    worker_cv.wait(lock, [&] { return !busy; });
    std::optional<Error> e = std::move(background_error);
    background_error.reset();
    return e;
}

void InSituEngine::Impl::rerender_loop(LiveView* view_source) {
    while (!rerender_quit) {
        const LiveView::Choice c = view_source->wait_rerender(0.25);
        if (rerender_quit) return;
        if (!c.due) continue;
        const std::shared_ptr<const Snapshot> newest = current();
        if (!newest || !newest->scene) continue; // nothing rendered yet: the next frame shows it
        std::shared_ptr<const Snapshot> snap;
        try {
            snap = coloured(newest, c.view.color_by);
        } catch (...) { // no memory for the recoloured copy: uncoloured, as before
            snap = newest;
        }
        int threads, scale;
        double tolerance;
        {
            std::lock_guard<std::mutex> lock(mutex);
            threads = render_threads;
            tolerance = render_tolerance;
            scale = reduced_scale;
        }
        // A reduced frame first (each side / scale), then the full one unless the client has
        // steered again meanwhile (then the next round starts with a reduced frame again).
        for (const bool reduced : {true, false}) {
            if (reduced && scale <= 1) continue;
            if (!reduced && scale > 1 && view_source->rerender_due()) break;
            ViewSettings v = c.view;
            if (reduced) {
                v.width = std::max(1, v.width / scale);
                v.height = std::max(1, v.height / scale);
            }
            FrameStats stats;
            stats.in_situ = snap->frame;
            stats.in_situ->blocked_s = -1.0; // no solver call
            RenderStats rs;
            Image img;
            Camera camera;
            try {
                const RenderConfig rc = render_config(v, *snap->model, threads, tolerance);
                camera = camera_for(v, *snap->model);
                img = fluidray::render(*snap->scene, camera, rc, &rs);
            } catch (...) { // a re-render that fails shows nothing; the next frame tries again
                break;
            }
            stats.model = snap->model.get();
            stats.render = rs;
            stats.width = v.width;
            stats.height = v.height;
            stats.mode = v.mode;
            stats.threads = threads;
            stats.color_by = v.color_by;
            stats.camera = camera;
            const std::string json = stats_json(stats);
            std::lock_guard<std::mutex> lock(publish_mutex);
            if (current()->generation != newest->generation) break; // a newer frame is out
            PublishedFrame p;
            p.step = snap->frame.step;
            p.time = snap->frame.time;
            p.rerender = true;
            p.reduced = reduced;
            p.view_tag = c.tag;
            p.image = &img;
            p.stats_json = &json;
            if (sink) sink(p);
            view_source->publish(p);
            std::lock_guard<std::mutex> counting(mutex);
            ++counters.frames_published;
            ++counters.frames_rendered;
        }
    }
}

std::shared_ptr<const Snapshot>
InSituEngine::Impl::coloured(const std::shared_ptr<const Snapshot>& snap,
                             const std::string& color_by) {
    if (color_by.empty() || detail::iequals(color_by, snap->model->attribute_name) ||
        !snap->attributes)
        return snap;
    const auto kept = std::find_if(snap->attributes->begin(), snap->attributes->end(),
                                   [&](const KeptAttribute& a) {
                                       return detail::iequals(a.name, color_by);
                                   });
    if (kept == snap->attributes->end()) return snap;
    std::shared_ptr<const std::vector<TriangleMesh>> scene_meshes;
    {
        std::lock_guard<std::mutex> lock(mutex);
        if (recoloured && recoloured->generation == snap->generation &&
            recoloured->meshes_revision == snap->meshes_revision &&
            detail::iequals(recoloured->model->attribute_name, kept->name))
            return recoloured;
        scene_meshes = meshes;
    }
    auto model = std::make_shared<SurfaceModel>(*snap->model);
    model->attribute_name = kept->name;
    model->attribute = kept->values;
    auto next = std::make_shared<Snapshot>(*snap);
    next->model = model;
    next->scene = std::make_shared<const Scene>(
        *model, scene_meshes ? *scene_meshes : std::vector<TriangleMesh>{});
    std::lock_guard<std::mutex> lock(mutex);
    recoloured = next;
    return next;
}

void InSituEngine::Impl::stop_rerenderer() {
    if (!rerenderer.joinable()) return;
    rerender_quit = true;
    if (LiveView* l = live_view.load()) l->stop();
    rerenderer.join();
}

void InSituEngine::execute(const FrameSource& source, const EngineSettings& s) {
    Impl& e = *impl_;
    const double started = Stopwatch::now_s();
    const Communicator& sc = e.solver_comm();
    // 1. The frame's shape (made by the source) and data, checked once; all ranks agree. Async:
    // a frame that finds any rank's worker still busy is skipped after the shape checks (as
    // a step skipped by `every`), so that a skipped call costs the solver next to nothing.
    FrameInput in;
    bool skipped = false, busy = false;
    const auto check_data = [&] {
        ValidateOptions checks;
        checks.color_by = s.view.color_by;
        checks.array_prefix = in.array_prefix;
        checks.rank = e.comm.rank;
        checks.ranks = e.comm.size;
        validate(in.particles, checks);
    };
    all_or_none(sc, [&] {
        in = source();
        skipped = in.step % s.every != 0;
        if (!skipped && !e.async) check_data(); // shape checks only on skipped steps
    });
    if (!skipped && e.async) {
        int any_busy;
        {
            std::lock_guard<std::mutex> lock(e.mutex);
            any_busy = e.busy;
        }
        if (sc.parallel())
            all_or_none(sc, [&] {
                detail::check_mpi(
                    MPI_Allreduce(MPI_IN_PLACE, &any_busy, 1, MPI_INT, MPI_MAX, sc.comm),
                    "MPI_Allreduce of the workers' state");
            });
        busy = any_busy != 0; // only this thread starts frames: it stays so until below
        if (!busy) all_or_none(sc, check_data);
    }
    auto record_call = [&] {
        std::lock_guard<std::mutex> lock(e.mutex);
        EngineCounters& c = e.counters;
        ++c.execute_calls;
        c.last_step = in.step;
        c.last_time = in.time;
        c.last_owned = static_cast<int64_t>(in.particles.count);
        c.last_ghosts = static_cast<int64_t>(in.particles.ghost_count);
        c.frames_processed += !skipped;
        c.frames_skipped += busy;
        c.blocked_s = Stopwatch::now_s() - started;
    };
    if (skipped || busy) {
        record_call();
        return;
    }

    // 2. The view: the live view's (rank 0's, broadcast) when someone watches. Nobody looks
    // and nothing is written: the frame is checked, nothing else.
    Job job;
    job.settings = s;
    LiveView::Choice choice;
    {
        LiveView* live = e.live_view.load();
        choice.view = s.view;
        choice.iso = s.iso;
        if (live) {
            choice = live->frame_view(s.view, s.iso);
            std::vector<std::string> names;
            for (const NamedArray& a : in.particles.attributes) names.push_back(a.name);
            live->set_attributes(names);
        }
        choice.watched = choice.watched || e.has_sink.load();
    }
    if (sc.parallel()) {
        ViewWire wire = to_wire(choice);
        all_or_none(sc, [&] {
            detail::check_mpi(MPI_Bcast(&wire, sizeof wire, MPI_BYTE, 0, sc.comm),
                              "MPI_Bcast of the view");
        });
        choice = from_wire(wire);
    }
    job.settings.view = choice.view;
    job.settings.iso = choice.iso;
    job.tag = choice.tag;
    if (!s.writes_images() && !s.writes_stats() && !s.keep_image && !choice.watched) {
        record_call();
        return;
    }
    job.step = in.step;
    job.time = in.time;
    job.solver_step_s = in.solver_step_s;

    // 3. Synchronous: the whole frame here.
    if (!e.async) {
        job.particles = in.particles;
        job.started = started;
        e.run(job);
        record_call();
        return;
    }

    // 4. Asynchronous (every worker idle, agreed above): the previous frame's error is
    // collected, the frame copied and handed to the worker.
    std::optional<Error> previous = e.drain(); // idle: returns at once
    all_or_none(sc, [&] {
        // One rank with a live view keeps every attribute (keep_attributes): copy them all.
        const bool all_attributes = !e.comm.parallel() && e.live_view.load();
        job.copy = std::make_unique<FrameCopy>(in.particles, job.settings.view.color_by,
                                               all_attributes);
    });
    job.particles = job.copy->frame;
    job.blocked_s = Stopwatch::now_s() - started;
    {
        std::lock_guard<std::mutex> lock(e.mutex);
        e.pending = std::move(job);
        e.busy = true;
    }
    e.worker_cv.notify_all();
    record_call();
    if (previous) throw *previous;
}

void InSituEngine::wait() {
    if (!impl_->async) return;
    if (std::optional<Error> e = impl_->drain()) throw *e;
}

void InSituEngine::render_again(const ViewSettings& view, const EngineSettings& s) {
    Impl& e = *impl_;
    wait(); // the worker is idle from here on, so comm is this thread's
    const std::shared_ptr<const Snapshot> snap = e.current();
    if (!snap)
        throw Error(Stage::Adaptor, ErrorCode::InvalidOperation,
                    "no model yet: no frame has been rendered (is any output or keep_image set?)");
    FrameStats stats;
    stats.in_situ = snap->frame;
    stats.in_situ->blocked_s = -1.0;
    e.render(snap, view, s, stats);
    all_or_none(e.comm, [&] { e.publish(stats, s, false, true, 0); });
}

} // namespace fluidray
