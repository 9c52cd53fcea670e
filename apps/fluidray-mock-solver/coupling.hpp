// coupling.hpp — the mock solver's only contact with fluidray: hands its arrays over through the
// C ABI (coupling.cpp) or does nothing when the tree is built without libfluidray
// (coupling_off.cpp).
#pragma once
#include "decomposition.hpp"
#include "sph.hpp"

#include <memory>
#include <mpi.h>
#include <string>

namespace fluidray::mock {

struct CouplingOptions {
    int width = 640;                   // image width, pixels; default 640
    int height = 360;                  // image height, pixels; default 360
    std::string mode = "opaque";       // opaque | shadows | ao | transparent
    int threads = 0;                   // OpenMP threads for fluidray; 0 = default
    std::string out_dir;               // frames and stats.jsonl; "" = fluidray writes nothing
    std::string color_by;              // "speed", "pressure", "density" or "" (uniform colour)
    std::string colormap = "viridis";  // viridis | coolwarm | greyscale
    std::string distribution = "auto"; // auto | halo | gather: how several ranks build the model
    bool neighbours = true;      // pass the solver's neighbour lists (false: fluidray searches)
    bool camera_tank = true;     // fixed camera on the tank (false: fluidray frames the fluid)
    bool tank_geometry = true;   // floor, back and left wall as static triangles (shadows, AO)
    double box[3] = {1, 1, 1};   // tank extent, m (for the fixed camera)
    std::string serve;           // frame server endpoint on rank 0; "" = no server
    std::string secret_key_file; // CURVE: the server's secret key; "" = no CURVE
    std::string allow_list_file; // CURVE: client public keys and their roles
    bool async = false;          // fluidray_execute copies and returns, frames in the background
    double tolerance = 0.0;      // config.tolerance (the error-bounded mode; 0 = off)
    bool periodic_z = false;     // the fluid wraps around in z: no back wall among the triangles
    // The solver's ghosts and lists as handed over (docs/ABI.md, "Ghosts and neighbour lists").
    // How each ghost's owner is told: "owner" (owner rank and index), "global" (particle_id:
    // every particle's global id, owned and ghosts) or "none" (fluidray's own halo).
    std::string ghost_ids = "owner";
    bool half_lists = false;    // the lists handed over hold each pair once (neighbour_half)
    double list_radius_h = 0.0; // the rows hold every particle within this many h_vis_i
};

// A command a steering client queued for the solver (fluidray_command, as C++).
struct SolverCommand {
    enum class Kind { none, pause, resume, stop, set };
    Kind kind = Kind::none;
    int64_t seq = 0;  // the server's order of solver commands
    std::string name; // set: the parameter
    double value = 0; // set: its new value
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
    // `lists` are full rows, or each pair once with half_lists.
    bool visualise(int64_t step, double time, double solver_step_s,
                   const std::vector<Particle>& parts, std::size_t owned, const GhostPlan& ghosts,
                   const NeighbourLists& lists);
    // fluidray_ghost_width_needed: the ghost layer fluidray needs when the largest h_vis is
    // `h_max`, m; 0 (after printing why) without a context or when the call failed.
    double ghost_width_needed(double h_max);
    // The solver's ghost layer, m: every particle within it of an owned one is a ghost; handed
    // over with every frame (ghost_width). 0 = unknown (the default).
    void set_ghost_width(double width);
    // The next queued command, or kind none (also without a context or a server). Collective.
    SolverCommand next_command();
    // Offers a solver parameter to steering clients, or updates its value after a change.
    void declare_parameter(const char* name, double min, double max, double value,
                           const char* description);
    // The frame server's bound endpoint on rank 0; "" elsewhere or without a server.
    std::string server_endpoint() const;
    // Waits for the frame running in the background (async), so the counts below are final;
    // false (after printing why) when that frame failed.
    bool wait();
    // Median wall time this rank spent inside fluidray_execute per call, s; 0 before any.
    double blocked_median_s() const;
    // Async: frames not started because the previous one still ran.
    int64_t frames_skipped() const;
    // One line about the backend and what it did, for the end-of-run log.
    std::string summary() const;

    struct Impl;

  private:
    std::unique_ptr<Impl> impl_;
};

} // namespace fluidray::mock
