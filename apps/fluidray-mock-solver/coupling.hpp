// coupling.hpp — the mock solver's only contact with fluidray: hands its arrays over through the
// C ABI (coupling.cpp) or does nothing when the tree is built without libfluidray
// (coupling_off.cpp).
#pragma once
#include "sph.hpp"

#include <memory>
#include <mpi.h>
#include <string>

namespace fluidray::mock {

struct CouplingOptions {
    int width = 640;                  // image width, pixels; default 640
    int height = 360;                 // image height, pixels; default 360
    std::string mode = "opaque";      // opaque | shadows | ao | transparent
    int threads = 0;                  // OpenMP threads for fluidray; 0 = default
    std::string out_dir;              // frames and stats.jsonl; "" = fluidray writes nothing
    std::string color_by;             // "speed", "pressure", "density" or "" (uniform colour)
    std::string colormap = "viridis"; // viridis | coolwarm | greyscale
    bool neighbours = true;    // pass the solver's neighbour lists (false: fluidray searches)
    bool camera_tank = true;   // fixed camera on the tank (false: fluidray frames the fluid)
    bool tank_geometry = true; // floor, back and left wall as static triangles (shadows, AO)
    double box[3] = {1, 1, 1}; // tank extent, m (for the fixed camera)
};

class Coupling {
  public:
    Coupling(const CouplingOptions& options, MPI_Comm comm);
    ~Coupling();
    Coupling(const Coupling&) = delete;
    Coupling& operator=(const Coupling&) = delete;

    // Whether a fluidray context exists (creation can fail; the solver runs on regardless).
    bool active() const;
    // Hands one timestep over; false (after printing why to stderr) when fluidray reported an
    // error. Never throws: visualisation must not take the solver down.
    bool visualise(int64_t step, double time, double solver_step_s,
                   const std::vector<Particle>& parts, std::size_t owned, std::size_t ghosts,
                   const NeighbourLists& lists);
    // One line about the backend and what it did, for the end-of-run log.
    std::string summary() const;

    struct Impl;

  private:
    std::unique_ptr<Impl> impl_;
};

} // namespace fluidray::mock
