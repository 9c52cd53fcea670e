// fluidray/insitu.hpp — the in-situ engine: one frame from a solver's views to a published image.
// It validates once, chooses the distribution, agrees on failure once across ranks,
// preprocesses, renders and publishes (images and the stats line into out_dir on rank 0, every
// published frame to an optional sink, and to the frame server through LiveView). Frames run
// on the caller's thread or, asynchronously, on a background thread of every rank; on rank 0 a
// live view's steering re-renders the cached model on a thread of its own. The C ABI
// (adaptor/) drives it; server/ implements LiveView.
#pragma once
#include "fluidray/frame.hpp"
#include "fluidray/model.hpp"
#include "fluidray/render.hpp"
#include <cstdint>
#include <functional>
#include <memory>
#include <string>
#include <vector>

namespace fluidray {

// How several ranks build the surface model; values match the C ABI's fluidray_distribution.
enum class Distribution : int32_t {
    Auto = 0,  // Halo with several ranks; one rank uses the solver's memory as it is
    Halo = 1,  // per-rank preprocessing with halos, the model all-gathered
    Gather = 2 // every rank gathers all owned particles and preprocesses the full frame
};

// What an image looks like: size, mode, colour mapping and camera. A re-render with another
// view is one value of this.
struct ViewSettings {
    int width = 1920;  // pixels, 1..16384
    int height = 1080; // pixels, 1..16384
    RenderMode mode = RenderMode::Opaque;
    std::string color_by; // attribute to colour map; "" = the uniform surface colour
    Colormap colormap = Colormap::Viridis;
    bool auto_range = true;                  // range from the attribute's min/max
    double range_min = 0.0, range_max = 1.0; // attribute units, when !auto_range
    bool camera_auto = true;                 // frame the model's bounds with auto_fov_deg
    double auto_fov_deg = 45.0;              // vertical field of view of the automatic camera
    Camera camera;                           // the explicit camera, used when !camera_auto
};

// Everything the engine does with a frame. The C ABI's fluidray_config and setters map onto it.
struct EngineSettings {
    int every = 1;   // work on steps with step % every == 0
    int threads = 0; // OpenMP threads per rank; 0 = the node's cores shared by its ranks
    Distribution distribution = Distribution::Auto;
    std::string out_dir;      // "" = write nothing
    bool write_images = true; // frame_%06d.png into out_dir (rank 0)
    bool write_stats = true;  // a line of stats.jsonl into out_dir (rank 0)
    bool keep_image = false;  // render for image() even when nothing is written
    ViewSettings view;
    std::vector<TriangleMesh> meshes; // static geometry (world units)
    uint64_t meshes_revision = 0;     // bumped on every change of meshes: the scene is rebuilt
    double iso = 0.2;                 // iso value of the surface field (PreprocessConfig::iso)
    double tolerance = 0.0;           // RenderConfig::tolerance (0 = the default settings)

    bool writes_images() const { return !out_dir.empty() && write_images; }
    bool writes_stats() const { return !out_dir.empty() && write_stats; }
};

// One timestep as the solver handed it over: views of its arrays plus the step's numbers.
struct FrameInput {
    int64_t step = 0;
    double time = 0.0;           // simulation time, solver units
    double solver_step_s = -1.0; // the solver's wall-clock seconds per step; < 0 unknown
    ParticleFrame particles;     // owned particles then ghosts; not yet validated
    std::string array_prefix;    // how errors name the arrays (ValidateOptions::array_prefix)
};

// Makes the FrameInput of this rank (the C ABI checks the shape of its structs here). It may
// throw on some ranks only: the engine agrees on its outcome with the data checks.
using FrameSource = std::function<FrameInput()>;

// A frame the engine published on rank 0: every rendered image, from execute and render_again.
struct PublishedFrame {
    int64_t step = 0;
    double time = 0.0;
    bool rerender = false;         // from render_again or a live re-render (same model)
    bool reduced = false;          // a live re-render's fast reduced-size frame; the full follows
    uint64_t view_tag = 0;         // LiveView::Choice::tag of the view rendered (0: none)
    const Image* image;            // RGBA8, row 0 at the top
    const std::string* stats_json; // the frame's stats, one JSON object (docs/ABI.md)
};
// Called on rank 0 on the thread that runs the engine; must not throw.
using FrameSink = std::function<void(const PublishedFrame&)>;

// Rank 0's side of a frame server (server/EngineLink implements it). The engine calls it from
// the solver's thread (frame_view, set_attributes), from the thread that runs a frame and
// from its re-render thread (publish, wait_rerender, rerender_due): implementations lock.
class LiveView {
  public:
    virtual ~LiveView() = default;
    struct Choice {
        bool watched = false; // someone is watching and visualisation is not paused
        bool due = false;     // wait_rerender: a steering change wants the model rendered again
        ViewSettings view;    // the view to render: the steered one, else the configured one
        double iso = 0.2;
        uint64_t tag = 0;     // handed back in PublishedFrame::view_tag
    };
    // For the next solver frame; `configured` and `iso` are the solver's settings.
    virtual Choice frame_view(const ViewSettings& configured, double iso) = 0;
    // Waits up to timeout_s for a steering change that needs a re-render; due = false when
    // none came (or stop() was called).
    virtual Choice wait_rerender(double timeout_s) = 0;
    // Whether a steering change is waiting (a reduced frame's full one is then not rendered).
    virtual bool rerender_due() = 0;
    // Wakes wait_rerender for good: the engine is going away.
    virtual void stop() = 0;
    // A rendered frame for the clients; copies what it keeps; must not throw.
    virtual void publish(const PublishedFrame& frame) noexcept = 0;
    // The attribute names of the newest frame (what color_by may name).
    virtual void set_attributes(const std::vector<std::string>& names) = 0;
};

// Counters and last timings (the C ABI's fluidray_info).
struct EngineCounters {
    int64_t execute_calls = 0;    // successful execute calls, skipped steps included
    int64_t frames_processed = 0; // not skipped by every
    int64_t frames_rendered = 0;  // images produced (execute and render_again)
    int64_t last_step = -1;
    double last_time = 0.0;
    int64_t last_owned = 0, last_ghosts = 0; // this rank, last successful frame
    int64_t last_particles = 0;              // all ranks
    int64_t thick_particles = 0;
    double preprocess_s = 0.0, render_s = 0.0, gather_s = 0.0;
    double blocked_s = 0.0;       // the solver's wall time in the last execute
    int64_t frames_skipped = 0;   // async: not started, the previous frame still ran
    int64_t frames_published = 0; // rank 0: frames given to the live view (re-renders too)
    int rank = 0, size = 1;
    bool async = false;
};

// Collective over its communicator: every rank calls every member function but image(),
// counters() and set_live(), in the same order with the same settings. A failure anywhere
// throws, on every rank, the lowest failing rank's fluidray::Error (Error::rank says which);
// the previous model and image stay.
class InSituEngine {
  public:
    // fortran_comm: MPI_Comm_c2f of the solver's communicator (duplicated), or -1 for no MPI.
    // async: execute() returns once the frame is checked and copied; the rest runs on a
    // background thread of every rank (with several ranks MPI must provide
    // MPI_THREAD_MULTIPLE, else Error(Stage::Parallel, ErrorCode::MPI)).
    explicit InSituEngine(int fortran_comm, bool async = false);
    ~InSituEngine();
    InSituEngine(const InSituEngine&) = delete;
    InSituEngine& operator=(const InSituEngine&) = delete;

    // The frame `source` makes, with `settings`: shape and data checks once (all ranks agree),
    // then, unless skipped by `every` or nobody needs an image (no output, no keep_image, no
    // sink, no live view watched), the model (distribution from settings), the image, and
    // publishing on rank 0. A frame with no particles on any rank gives an image of the
    // background (and the static triangles). Async: a frame that finds the previous one still
    // running on any rank is skipped on all after its shape checks
    // (counters().frames_skipped); an error of the
    // previous background frame is thrown here, prefixed "step N (background): ", after this
    // frame has been started.
    void execute(const FrameSource& source, const EngineSettings& settings);
    // Waits for the background frame and throws its error; at once when there is none.
    void wait();
    // Renders the last model again with `view` (its colour attribute must be the model's, or
    // ""), and the meshes of `settings`; publishes to the sink, writes no files. Throws
    // ErrorCode::InvalidOperation before any model.
    void render_again(const ViewSettings& view, const EngineSettings& settings);
    // Every image published from now on goes to `sink` too (rank 0); empty = none.
    void set_sink(FrameSink sink);
    // Rank 0 (ignored elsewhere): frames follow `live`'s view while it is watched, and its
    // steering re-renders the newest model on a thread of the engine's, with a frame of each
    // side divided by reduced_scale first (1 = none). With one rank the engine keeps every
    // attribute of the frame per surface kernel beside the model (asynchronous: the copy
    // holds them all), so that a steered color_by re-renders coloured at once; with several
    // ranks the model has its one attribute and another shows from the next frame. `live`
    // must outlive the engine or the next set_live(nullptr).
    void set_live(LiveView* live, int reduced_scale = 2);
    // The last image on rank 0; nullptr elsewhere or before any.
    const Image* image() const;
    EngineCounters counters() const;

    struct Impl;

  private:
    std::unique_ptr<Impl> impl_;
};

} // namespace fluidray
