// decomposition.hpp — slab domain decomposition of the mock solver along x: load balance by
// particle count, migration of particles that leave their slab, ghost exchange.
#pragma once
#include "sph.hpp"

#include <mpi.h>
#include <vector>

namespace fluidray::mock {

// Slab r owns x in [cuts[r], cuts[r+1]); cuts[0] = -inf and cuts[ranks] = +inf.
struct Slabs {
    std::vector<double> cuts;
    int owner(double x) const;
};

// Cuts that split the particles of `x_hist` (counts over `bins` equal bins on [0, length))
// into `ranks` slabs of about equal count; deterministic, from integer counts only.
Slabs balanced_slabs(const std::vector<int64_t>& x_hist, double length, int ranks);

// The same, from the owned particles of every rank (one integer all-reduce).
Slabs rebalance(const std::vector<Particle>& parts, std::size_t owned, double length,
                MPI_Comm comm);

// Histogram of particle x over `bins` bins on [0, length), for balanced_slabs.
std::vector<int64_t> x_histogram(const std::vector<Particle>& parts, std::size_t owned,
                                 double length, int bins = 4096);

// Drops the ghosts, sends owned particles that left this rank's slab to their owner and
// appends the ones received; returns the new owned count (parts is resized to it).
std::size_t migrate(std::vector<Particle>& parts, std::size_t owned, const Slabs& slabs,
                    MPI_Comm comm);

// Which owned particles went to which rank as ghosts, so they can be re-sent in place, and what
// the receiver knows of each ghost it holds.
struct GhostPlan {
    std::vector<int> send_counts, send_displs, recv_counts, recv_displs; // in particles
    std::vector<int32_t> send_index;
    std::vector<signed char> send_shift; // periods added to z: +1, -1 (an image) or 0
    double period = 0.0;                 // z period, m; 0 = not periodic
    std::size_t ghosts = 0;
    // Per ghost, the first ghost first: the owning rank (the receive segment it arrived in),
    // its index among the owner's owned particles (sent along with it, once per build) and
    // whether it is a periodic image (1) or the particle itself (0).
    std::vector<int32_t> owner, owner_index, periodic;
};

// Appends, as ghosts, every particle of other ranks within `width` of this rank's slab and,
// with `period` > 0 (z periodic, 0 <= z < period), the periodic images within `width` of the
// slab and of the box's z faces, this rank's own particles' images included. Images need
// width < period (one image per side).
GhostPlan exchange_ghosts(std::vector<Particle>& parts, std::size_t owned, const Slabs& slabs,
                          double width, double period, MPI_Comm comm);

// Re-sends the current values of the same ghosts (after the owners changed e.g. their kinds).
void refresh_ghosts(std::vector<Particle>& parts, std::size_t owned, const GhostPlan& plan,
                    MPI_Comm comm);

// Sorts the owned particles by a coarse cell (x-major), ties by id: memory locality only.
void sort_owned(std::vector<Particle>& parts, std::size_t owned, double cell);

} // namespace fluidray::mock
