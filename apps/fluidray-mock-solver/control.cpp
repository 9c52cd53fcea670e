// control.cpp — pause, resume, stop and the gravity parameter from steering clients
// (control.hpp).
#include "control.hpp"

#include <chrono>
#include <cstdio>
#include <mpi.h>
#include <thread>

namespace fluidray::mock {

namespace {

// The parameter clients may set: its effect (the column falls faster or slower) shows within a
// few frames, and any value in the range keeps the run stable, because c0 and dt stay those of
// the initial gravity: at 20 m/s^2 the largest speed stays below 0.15 c0 and dt below the
// gravity bound 0.25 sqrt(h / g).
constexpr const char* parameter = "gravity";
constexpr double gravity_min = 0.0, gravity_max = 20.0;
constexpr const char* description = "gravitational acceleration along -y, m/s^2";

// Time between two polls while paused: short against a person's reaction, long against a
// collective call.
constexpr auto pause_poll = std::chrono::milliseconds(5);

} // namespace

SolverControl::SolverControl(Coupling& coupling, SphConfig& sph, bool log)
    : coupling_(coupling), sph_(sph), log_(log) {
    coupling_.declare_parameter(parameter, gravity_min, gravity_max, sph_.gravity, description);
}

bool SolverControl::before_step(int step) {
    const double t0 = MPI_Wtime();
    bool go_on = true;
    for (;;) {
        const SolverCommand c = coupling_.next_command();
        if (c.kind == SolverCommand::Kind::none) {
            if (!paused_) break;
            std::this_thread::sleep_for(pause_poll);
            continue;
        }
        if (!apply(c, step)) {
            go_on = false;
            break;
        }
    }
    paused_s_ += MPI_Wtime() - t0;
    return go_on;
}

bool SolverControl::apply(const SolverCommand& c, int step) {
    const long long seq = static_cast<long long>(c.seq);
    switch (c.kind) {
    case SolverCommand::Kind::pause:
        if (log_) std::printf("solver command %lld at step %d: pause\n", seq, step);
        paused_ = true;
        break;
    case SolverCommand::Kind::resume:
        if (log_) std::printf("solver command %lld at step %d: resume\n", seq, step);
        paused_ = false;
        break;
    case SolverCommand::Kind::stop:
        if (log_) std::printf("solver command %lld at step %d: stop\n", seq, step);
        paused_ = false;
        break;
    case SolverCommand::Kind::set:
        set(c, step);
        break;
    case SolverCommand::Kind::none:
        break;
    }
    if (log_) std::fflush(stdout);
    return c.kind != SolverCommand::Kind::stop;
}

void SolverControl::set(const SolverCommand& c, int step) {
    const long long seq = static_cast<long long>(c.seq);
    // The server checks name and range against the declaration; this guards the physics
    // against a server of another version.
    if (c.name != parameter || !(c.value >= gravity_min && c.value <= gravity_max)) {
        if (log_)
            std::printf("solver command %lld at step %d: set %s = %g ignored (only %s in "
                        "[%g, %g])\n",
                        seq, step, c.name.c_str(), c.value, parameter, gravity_min, gravity_max);
        return;
    }
    if (log_)
        std::printf("solver command %lld at step %d: set %s %g -> %g m/s^2\n", seq, step, parameter,
                    sph_.gravity, c.value);
    sph_.gravity = c.value;
    coupling_.declare_parameter(parameter, gravity_min, gravity_max, sph_.gravity, description);
}

} // namespace fluidray::mock
