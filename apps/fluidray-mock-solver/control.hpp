// control.hpp — the solver's side of the simulation steering channel: pause, resume, stop and
// the one steerable parameter (gravity), taken from fluidray_next_command once per step.
#pragma once
#include "coupling.hpp"
#include "sph.hpp"

namespace fluidray::mock {

class SolverControl {
  public:
    // Declares the parameter with the config's current value. `log` (rank 0) prints each
    // command applied.
    SolverControl(Coupling& coupling, SphConfig& sph, bool log);

    // Applies every command queued before step `step`; while paused, keeps polling (a few ms
    // apart) until resume or stop. Returns false when a stop arrived: the run ends here.
    // Collective: every rank gets the same commands, so all stay in step.
    bool before_step(int step);

    double paused_s() const { return paused_s_; } // wall time spent paused so far

  private:
    // Applies one command; false on stop.
    bool apply(const SolverCommand& c, int step);
    void set(const SolverCommand& c, int step);

    Coupling& coupling_;
    SphConfig& sph_;
    bool log_;
    bool paused_ = false;
    double paused_s_ = 0.0;
};

} // namespace fluidray::mock
