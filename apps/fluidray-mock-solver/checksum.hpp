// checksum.hpp — checksums of the mock solver's state: a raw-memory hash proving fluidray left the
// solver's arrays alone, and a rank-count independent hash of the physical state.
#pragma once
#include "sph.hpp"

#include <cstdint>
#include <initializer_list>
#include <mpi.h>

namespace fluidray::mock {

// FNV-1a over the bytes of every particle (owned + ghosts) and of each int32 array the solver
// hands over beside them (lists, ghost owners).
uint64_t memory_checksum(const std::vector<Particle>& parts,
                         std::initializer_list<const std::vector<int32_t>*> arrays);

// Sum over all owned particles of all ranks of a hash of (id, position, velocity, density,
// kind): the same for any rank count exactly when the state is bitwise the same.
uint64_t state_checksum(const std::vector<Particle>& parts, std::size_t owned, MPI_Comm comm);

} // namespace fluidray::mock
