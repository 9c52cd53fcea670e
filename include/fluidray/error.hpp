// fluidray/error.hpp — the one exception type of the C++ API; it names the stage that failed.
#pragma once
#include <stdexcept>
#include <string>

namespace fluidray {

// Which stage of the data flow raised an error; printed as the message prefix.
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

// Error carries the failing stage; what() reads "<stage>: <message>".
class Error : public std::runtime_error {
  public:
    Error(Stage stage, const std::string& message)
        : std::runtime_error(std::string(stage_name(stage)) + ": " + message), stage_(stage) {}
    Stage stage() const noexcept { return stage_; }

  private:
    Stage stage_;
};

} // namespace fluidray
