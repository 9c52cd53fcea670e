// Connected components of the thick boundary (paper §4.2 "Compute connected components").
#pragma once
#include "preprocess/grid.hpp"
#include "preprocess/workspace.hpp"

namespace fluidray::detail {

// Union-find over the thick particles [0, ws.n_thick): i and j are connected when
// |x_i - x_j| <= r_component max(h_i, h_j) (symmetric, inclusive). `thick_grid` indexes
// exactly the thick particles. Fills ws.component (size ws.size()): a thick particle gets
// the smallest regrouped index of its component, so ids do not depend on thread count;
// inner particles get -1 (they match every component). Returns the number of components.
std::size_t connected_components(Workspace& ws, const HashGrid& thick_grid,
                                 const PreprocessConfig& config);

} // namespace fluidray::detail
