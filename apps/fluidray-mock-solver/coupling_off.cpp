// coupling_off.cpp — the coupling when the tree has no libfluidray yet: the solver runs alone.
#include "coupling.hpp"

namespace fluidray::mock {

struct Coupling::Impl {};

Coupling::Coupling(const CouplingOptions&, MPI_Comm) {}
Coupling::~Coupling() = default;
bool Coupling::active() const {
    return false;
}
bool Coupling::visualise(int64_t, double, double, const std::vector<Particle>&, std::size_t,
                         const GhostPlan&, const NeighbourLists&) {
    return true;
}
double Coupling::ghost_width_needed(double) {
    return 0.0;
}
void Coupling::set_ghost_width(double) {}
SolverCommand Coupling::next_command() {
    return {};
}
void Coupling::declare_parameter(const char*, double, double, double, const char*) {}
std::string Coupling::server_endpoint() const {
    return "";
}
bool Coupling::wait() {
    return true;
}
double Coupling::blocked_median_s() const {
    return 0.0;
}
int64_t Coupling::frames_skipped() const {
    return 0;
}
std::string Coupling::summary() const {
    return "fluidray: not built (solver only)";
}

} // namespace fluidray::mock
