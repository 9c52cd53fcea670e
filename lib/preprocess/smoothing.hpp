// Laplacian smoothing of thick-boundary positions (paper §4.2 "Smooth particle positions",
// eq. 4–5) and the neighbour cache that the kernels and densities reuse.
#pragma once
#include "preprocess/grid.hpp"
#include "preprocess/workspace.hpp"

namespace fluidray::detail {

// One Jacobi pass from the original positions for every thick particle i:
//   x̄_i = (1 - λ_i) x_i + λ_i Σ_j w_ij x_j / Σ_j w_ij,
// j over particles within r_s = r_smooth h_i (i itself with w_ii = 1),
// w_ij = 1 - (d_ij / r_s)^3 when d_ij < r_s and (c_i == c_j or j is inner), else 0;
// λ_i = lambda, or lambda_isolated when N_i < isolated_neighbours. Inner particles keep x.
// Fills ws.xs (size ws.size()) and the cache ws.nb_offset / ws.nb_index: for each thick i the
// particles j != i within r_s h_i of x_i, in search order. Needs ws.component.
void smooth_positions(Workspace& ws, const NeighbourSearch& search, const PreprocessConfig& config);

} // namespace fluidray::detail
