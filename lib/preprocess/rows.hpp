// SolverRows: the solver's neighbour rows as the stages read them, every pair in both of its
// rows. Half lists (each pair once) are expanded here, once per frame; full lists are viewed
// as they are. Self entries need no work in either: a search skips a row's own particle.
#pragma once
#include "fluidray/frame.hpp"
#include <cstdint>
#include <vector>

namespace fluidray::detail {

class SolverRows {
  public:
    SolverRows() = default;
    // Rows for the owned particles of `frame` (validated, with lists). A half list becomes a
    // CSR of both directions without self entries: row i holds first the particles whose rows
    // list i, ascending, then its own entries in their order (so the expansion of a half list
    // of sorted rows j > i is the sorted full list). Throws Error(Stage::Input) when a pair
    // is listed in both of its rows (it would count twice).
    explicit SolverRows(const ParticleFrame& frame);
    SolverRows(const SolverRows&) = delete;
    SolverRows& operator=(const SolverRows&) = delete;

    const ArrayView& offsets() const { return offsets_; }
    const ArrayView& indices() const { return indices_; }
    bool expanded() const { return !offset_.empty(); }

  private:
    ArrayView offsets_, indices_;
    std::vector<int64_t> offset_;
    std::vector<int32_t> index_;
};

} // namespace fluidray::detail
