// Communicator: the MPI communicator a context works on, or "no MPI" (one process that never
// calls MPI), plus all_or_none, the one agreement every failing step goes through.
#pragma once
// Only MPI's C API is used; OpenMPI's deprecated C++ bindings would need libmpi_cxx.
#ifndef OMPI_SKIP_MPICXX
#define OMPI_SKIP_MPICXX 1
#endif
#ifndef MPICH_SKIP_MPICXX
#define MPICH_SKIP_MPICXX 1
#endif
#include <functional>
#include <mpi.h>
#include <string>
#include <utility>

namespace fluidray {

// Owns a duplicate of the solver's communicator, so fluidray's messages never mix with the
// solver's and its error handler (errors return codes) does not touch the solver's.
class Communicator {
  public:
    MPI_Comm comm = MPI_COMM_NULL; // MPI_COMM_NULL when mpi is false
    bool mpi = false;              // false: a single process, no MPI call is ever made
    int rank = 0;
    int size = 1;
    int node_ranks = 1; // ranks of this communicator on this node (sharing its cores)

    // From a Fortran handle (MPI_Comm_c2f), duplicated (collective); -1 means no MPI. Throws
    // Error(Stage::Parallel) when MPI is not initialised or the handle is not a communicator.
    static Communicator from_fortran(int handle);
    // A single process without MPI.
    static Communicator none() { return {}; }
    bool parallel() const { return mpi && size > 1; }
    // OpenMP threads for this rank when the user asked for the default (0): the cores' default
    // shared among the ranks on this node, at least 1; `requested` > 0 is returned as is.
    int threads(int requested) const;

    Communicator() = default;
    Communicator(Communicator&& o) noexcept { *this = std::move(o); }
    Communicator& operator=(Communicator&& o) noexcept;
    Communicator(const Communicator&) = delete;
    Communicator& operator=(const Communicator&) = delete;
    // Frees the duplicate (collective), unless MPI is already finalised.
    ~Communicator();
};

// Collective: runs fn on every rank; when it throws on any rank, every rank throws the lowest
// failing rank's error as data: an Error with that rank's stage, code and message, attributed
// to that rank when there are several (Error::rank). std::bad_alloc travels as
// ErrorCode::OutOfMemory, any other exception as ErrorCode::Unknown. So all ranks fail a step
// together with one message, and nobody is left waiting in a later collective. Without MPI, fn
// runs and its exceptions pass through unchanged.
void all_or_none(const Communicator& comm, const std::function<void()>& fn);

} // namespace fluidray
