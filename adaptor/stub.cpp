// The stub backend (libfluidray_stub): same ABI, checks every argument and array exactly like
// libfluidray and records the calls, but renders nothing; needs neither Embree nor ZeroMQ.
#include "backend.hpp"
#include "parallel/mpi_util.hpp"
#include "views.hpp"
// Only MPI's C API is used; OpenMPI's deprecated C++ bindings would need libmpi_cxx.
#ifndef OMPI_SKIP_MPICXX
#define OMPI_SKIP_MPICXX 1
#endif
#ifndef MPICH_SKIP_MPICXX
#define MPICH_SKIP_MPICXX 1
#endif
#include <mpi.h>

#include <chrono>

namespace fluidray::detail {

namespace {

class StubBackend final : public Backend {
  public:
    explicit StubBackend(const Settings& settings) : settings_(settings) {
        if (!settings.serve.endpoint.empty())
            throw Error(Stage::Adaptor, ErrorCode::Unsupported,
                        "the stub backend has no frame server (config->serve_endpoint)");
        info_.last_step = -1;
        info_.size = 1;
        info_.is_stub = 1;
        if (settings.comm != FLUIDRAY_COMM_NONE) {
            int initialised = 0, finalised = 0;
            detail::check_mpi(MPI_Initialized(&initialised), "MPI_Initialized");
            detail::check_mpi(MPI_Finalized(&finalised), "MPI_Finalized");
            if (!initialised || finalised)
                throw Error(Stage::Parallel,
                            "config->comm is a communicator but MPI is not initialised "
                            "(call MPI_Init first, or pass FLUIDRAY_COMM_NONE)");
            MPI_Comm comm = MPI_Comm_f2c(settings.comm);
            if (comm == MPI_COMM_NULL)
                throw Error(Stage::Adaptor, "config->comm " + std::to_string(settings.comm) +
                                                " is not a valid communicator");
            int rank = 0, size = 1;
            detail::check_mpi(MPI_Comm_rank(comm, &rank), "MPI_Comm_rank of config->comm");
            detail::check_mpi(MPI_Comm_size(comm, &size), "MPI_Comm_size of config->comm");
            info_.rank = rank;
            info_.size = size;
        }
    }

    void execute(const fluidray_frame& frame) override {
        const auto start = std::chrono::steady_clock::now();
        // The same checks as the engine's: shapes on every call, data on processed steps.
        const FrameInput in = frame_input(frame);
        if (in.step % settings_.engine.every == 0) {
            ValidateOptions checks;
            checks.color_by = settings_.engine.view.color_by;
            checks.array_prefix = in.array_prefix;
            checks.rank = info_.rank;
            checks.ranks = info_.size;
            validate(in.particles, checks);
            ++info_.frames_processed;
            info_.last_owned = static_cast<int64_t>(in.particles.count);
            info_.last_ghosts = static_cast<int64_t>(in.particles.ghost_count);
            info_.last_particles = info_.last_owned; // this rank only: the stub never communicates
        }
        ++info_.execute_calls;
        info_.last_step = in.step;
        info_.last_time = in.time;
        info_.blocked_s =
            std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    }

    void render_again() override {
        if (info_.frames_processed == 0)
            throw Error(Stage::Adaptor, ErrorCode::InvalidOperation,
                        "no frame has been executed yet");
    }

    void image(const uint8_t**, int32_t*, int32_t*) override {
        throw Error(Stage::Adaptor, ErrorCode::Unsupported, "the stub backend renders no images");
    }

    void write_image(const std::string&) override {
        throw Error(Stage::Adaptor, ErrorCode::Unsupported, "the stub backend renders no images");
    }

    fluidray_info info() const override { return info_; }

    // Frames run inside fluidray_execute even with config->async (info.async stays 0), so
    // there is nothing to wait for.
    void wait() override {}

    // Without a server no client can queue a command.
    fluidray_command next_command() override {
        fluidray_command none{};
        none.kind = FLUIDRAY_COMMAND_NONE;
        return none;
    }

    void declare_parameter(const std::string&, double, double, double,
                           const std::string&) override {}

    const std::string& server_endpoint() const override { return no_endpoint_; }

  private:
    const Settings& settings_;
    fluidray_info info_{};
    const std::string no_endpoint_;
};

} // namespace

std::unique_ptr<Backend> make_backend(const Settings& settings) {
    return std::make_unique<StubBackend>(settings);
}

bool is_stub_backend() {
    return true;
}

} // namespace fluidray::detail
