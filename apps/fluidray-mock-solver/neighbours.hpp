// neighbours.hpp — the mock solver's neighbour search: a cell list over owned + ghost particles
// giving CSR lists for the owned ones, each row sorted by global id (decomposition independent).
#pragma once
#include "sph.hpp"

namespace fluidray::mock {

// Lists every j != i among parts[0, parts.size()) with |x_i - x_j| < max(2 h_ij, 1.25 h_vis_i)
// + skin, h_ij = (h_i + h_j) / 2, for the first `owned` particles: the SPH support of the pair
// and the radius fluidray wants (r_s = 1.25 h), so one list serves both. Not symmetric: a coarse
// particle next to the refined region lists the fine ones out to its own 1.25 h_vis. With a
// skin the lists stay complete (a superset; every user filters by distance) until some particle
// has moved skin / 2.
void build_neighbours(const std::vector<Particle>& parts, std::size_t owned, double skin,
                      NeighbourLists& out);

// The pair list a solver using Newton's third law keeps, from the rows above: each pair once,
// in the row of the lower global id when both particles are owned, in the owned particle's row
// when the other is a ghost (ghosts have no rows). A pair is in it when either row lists it, so
// the list expanded into both directions holds every row above (rows sorted by id).
void half_lists(const std::vector<Particle>& parts, std::size_t owned, const NeighbourLists& full,
                NeighbourLists& out);

} // namespace fluidray::mock
