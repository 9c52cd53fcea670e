// fluidray/error.hpp — the one exception type of the C++ API. An Error carries what failed as
// data: the stage, the kind of failure (ErrorCode, one to one with the C ABI's fluidray_status),
// the rank that failed first (when several took part) and the message. Boundaries format it.
#pragma once
#include <cstdint>
#include <stdexcept>
#include <string>

namespace fluidray {

// Which stage of the data flow raised an error.
enum class Stage : int {
    Input = 0,      // validation of a ParticleFrame or of a config struct
    Grid = 1,       // hash grid and neighbour search
    Boundary = 2,   // boundary classification and thick boundary
    Components = 3, // connected components
    Smoothing = 4,  // Laplacian smoothing of positions
    Scaling = 5,    // kernel scaling fit ks(h)
    Kernels = 6,    // anisotropic kernels
    Density = 7,    // bounds, densities, coefficients
    Render = 8,     // Embree scenes and ray tracing
    IO = 9,         // particle files, images, meshes
    Parallel = 10,  // MPI distribution
    Adaptor = 11,   // the C ABI
};

// Lower-case name of a stage ("input", "grid", ...).
const char* stage_name(Stage s) noexcept;

// The kind of failure; values equal the C ABI's fluidray_status (pinned in tests/abi).
enum class ErrorCode : int32_t {
    InvalidArgument = 1,  // bad input or arguments
    InvalidOperation = 2, // not possible in the current state (nothing rendered yet)
    OutOfMemory = 3,
    Preprocess = 4, // a preprocessing stage failed
    Render = 5,
    IO = 6,
    MPI = 7,
    Unsupported = 8, // not in this build (the stub backend)
    Unknown = 9,
};

// The code an error of this stage has unless it says otherwise: Input and Adaptor are bad
// arguments, Render, IO and Parallel their own, every preprocessing stage Preprocess.
ErrorCode default_code(Stage s) noexcept;

class Error : public std::runtime_error {
  public:
    Error(Stage stage, const std::string& message) : Error(stage, default_code(stage), message) {}
    Error(Stage stage, ErrorCode code, const std::string& message, int rank = -1);
    Stage stage() const noexcept { return stage_; }
    ErrorCode code() const noexcept { return code_; }
    // The rank that failed first when a collective step failed on several; -1 when the error
    // did not go through an agreement (one process, or before it).
    int rank() const noexcept { return rank_; }
    // The message alone, without stage or rank.
    const std::string& message() const noexcept { return message_; }
    // The same error, attributed to `rank`.
    Error on_rank(int rank) const { return Error(stage_, code_, message_, rank); }

  private:
    Stage stage_;
    ErrorCode code_;
    int rank_;
    std::string message_;
};
// what() reads "<stage>: <message>", prefixed "rank <r>: " when rank() >= 0: the C++ form.

} // namespace fluidray
