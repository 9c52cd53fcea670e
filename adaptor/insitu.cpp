// The in-situ backend of libfluidray: turns the C structs into the engine's views and settings
// and calls the engine (lib/insitu); on rank 0 it also runs the frame server (server/) when the
// config names an endpoint. It owns no policy of its own.
#include "fluidray/insitu.hpp"
#include "backend.hpp"
#include "fluidray/io.hpp"
#include "parallel/communicator.hpp"
#include "parallel/mpi_util.hpp"
#include "server/engine_link.hpp"
#include "server/frame_server.hpp"
#include "views.hpp"
#include <cstring>
#include <optional>

namespace fluidray::detail {

namespace {

// The rank-0 frame server and its link to the engine.
struct Live {
    server::EngineLink link;
    server::FrameServer server;

    Live(const server::ServerConfig& config, const std::string& snapshot_dir)
        : link(config.view, snapshot_dir), server(config, &link) {
        link.attach(&server);
    }
};

server::ServerConfig server_config(const Settings& s) {
    server::ServerConfig c;
    c.endpoint = s.serve.endpoint;
    c.allow_remote = s.serve.allow_remote;
    c.max_clients = s.serve.max_clients;
    c.curve_secret_key_file = s.serve.secret_key_file;
    c.curve_allow_list_file = s.serve.allow_list_file;
    c.heartbeat_s = s.serve.heartbeat_s;
    c.client_timeout_s = s.serve.timeout_s;
    const ViewSettings& v = s.engine.view;
    c.view.width = v.width;
    c.view.height = v.height;
    c.view.mode = v.mode;
    c.view.color_by = v.color_by;
    c.view.colormap = v.colormap;
    c.view.auto_range = v.auto_range;
    c.view.range_min = v.range_min;
    c.view.range_max = v.range_max;
    c.view.camera_auto = v.camera_auto;
    c.view.auto_fov_deg = v.auto_fov_deg;
    c.view.camera = v.camera;
    c.view.iso = s.engine.iso;
    return c;
}

class InSituBackend final : public Backend {
  public:
    explicit InSituBackend(const Settings& settings)
        : settings_(settings), engine_(settings.comm, settings.async) {
        if (settings.serve.endpoint.empty()) return;
        control_ = Communicator::from_fortran(settings.comm);
        // The server lives on rank 0; every rank learns whether it started.
        all_or_none(control_, [&] {
            if (engine_.counters().rank != 0) return;
            try {
                live_.emplace(server_config(settings), settings.engine.out_dir);
            } catch (const server::ServerError& e) {
                throw Error(Stage::Adaptor, ErrorCode::IO, e.what());
            }
            endpoint_ = live_->server.endpoint();
            engine_.set_live(&live_->link, settings.serve.reduced_scale);
        });
    }

    ~InSituBackend() override {
        // The engine's threads call the link: stop them before the link goes.
        engine_.set_live(nullptr);
    }

    void execute(const fluidray_frame& frame) override {
        engine_.execute([&] { return frame_input(frame); }, settings_.engine);
    }

    void render_again() override { engine_.render_again(settings_.engine.view, settings_.engine); }

    void image(const uint8_t** rgba, int32_t* width, int32_t* height) override {
        const Image* img = engine_.image();
        if (img == nullptr && engine_.counters().rank != 0) return;
        if (img == nullptr)
            throw Error(Stage::Adaptor, ErrorCode::InvalidOperation,
                        "no image yet: set keep_image or an output, then call fluidray_execute");
        *rgba = img->rgba.data();
        *width = img->width;
        *height = img->height;
    }

    void write_image(const std::string& path) override {
        if (engine_.counters().rank != 0) return;
        const Image* img = engine_.image();
        if (img == nullptr)
            throw Error(Stage::Adaptor, ErrorCode::InvalidOperation,
                        "no image yet to write to '" + path + "'");
        fluidray::write_image(path, *img);
    }

    fluidray_info info() const override {
        const EngineCounters c = engine_.counters();
        fluidray_info i{};
        i.execute_calls = c.execute_calls;
        i.frames_processed = c.frames_processed;
        i.frames_rendered = c.frames_rendered;
        i.last_step = c.last_step;
        i.last_time = c.last_time;
        i.last_owned = c.last_owned;
        i.last_ghosts = c.last_ghosts;
        i.last_particles = c.last_particles;
        i.thick_particles = c.thick_particles;
        i.preprocess_s = c.preprocess_s;
        i.render_s = c.render_s;
        i.gather_s = c.gather_s;
        i.rank = c.rank;
        i.size = c.size;
        i.blocked_s = c.blocked_s;
        i.frames_skipped = c.frames_skipped;
        i.frames_published = c.frames_published;
        i.server_clients = live_ ? live_->server.stats().clients : 0;
        i.async = c.async;
        return i;
    }

    void wait() override { engine_.wait(); }

    fluidray_command next_command() override {
        fluidray_command c{};
        if (settings_.serve.endpoint.empty()) return c; // no server on any rank
        if (live_)
            if (const std::optional<server::SolverCommand> q = live_->server.next_solver_command()) {
                c.kind = 1 + static_cast<int32_t>(q->kind); // Pause = 0 -> FLUIDRAY_COMMAND_PAUSE
                c.seq = static_cast<int64_t>(q->seq);
                c.value = q->value;
                std::strncpy(c.name, q->name.c_str(), sizeof c.name - 1);
            }
        if (control_.parallel())
            all_or_none(control_, [&] {
                check_mpi(MPI_Bcast(&c, sizeof c, MPI_BYTE, 0, control_.comm),
                          "MPI_Bcast of the solver command");
            });
        return c;
    }

    void declare_parameter(const std::string& name, double min, double max, double value,
                           const std::string& description) override {
        if (live_) live_->server.declare_solver_parameter({name, min, max, value, description});
    }

    const std::string& server_endpoint() const override { return endpoint_; }

  private:
    const Settings& settings_;
    InSituEngine engine_;
    // With a server: the server's start and the solver commands are agreed on a communicator
    // of their own (the engine's may be busy on its background thread).
    Communicator control_;
    std::optional<Live> live_; // rank 0 with an endpoint
    std::string endpoint_;     // "" elsewhere
};

} // namespace

std::unique_ptr<Backend> make_backend(const Settings& settings) {
    return std::make_unique<InSituBackend>(settings);
}

bool is_stub_backend() {
    return false;
}

} // namespace fluidray::detail
