// Neighbour counts, boundary classification and the thick boundary (paper §4.2 "Determine
// thick boundary").
#pragma once
#include "preprocess/grid.hpp"
#include "preprocess/workspace.hpp"
#include <cstdint>
#include <vector>

namespace fluidray::detail {

// What classify_boundary found, counted over all workspace particles (ghosts included).
struct BoundaryCounts {
    std::size_t boundary = 0; // free surface + wall + isolated
    std::size_t isolated = 0;
    std::size_t thick = 0;
};

// One neighbourhood pass over every particle i (radius max(1, r_boundary) h_i):
//  - N_i = other particles within h_i (inclusive) into ws.neighbours_h;
//  - N_i < isolated_neighbours: ws.kind[i] = Isolated (overrides the solver's kind);
//  - kinds_from_solver == false: ws.kind[i] = FreeSurface when the centre of mass of the
//    other particles within h_i lies farther than com_offset h_i from x_i, else Inner
//    (the centre-of-mass rule; a full neighbourhood is balanced, a surface one is not), or
//    when their RMS distance is at most com_offset h_i (a point-like cluster encloses nothing);
//  - boundary = FreeSurface, Wall or Isolated; every particle within r_boundary h_b of a
//    boundary particle b (b's own h, inclusive, b included) is flagged in `thick`.
// ws.x, ws.h, ws.kind (solver kinds, or anything when !kinds_from_solver) must be filled.
BoundaryCounts classify_boundary(Workspace& ws, const NeighbourSearch& search,
                                 bool kinds_from_solver, const PreprocessConfig& config,
                                 std::vector<uint8_t>& thick);

inline bool is_boundary_kind(int32_t k) {
    return k == static_cast<int32_t>(Kind::FreeSurface) || k == static_cast<int32_t>(Kind::Wall) ||
           k == static_cast<int32_t>(Kind::Isolated);
}

} // namespace fluidray::detail
