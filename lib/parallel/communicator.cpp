// Fortran-handle conversion and the failure agreement over a communicator.
#include "communicator.hpp"
#include "fluidray/error.hpp"
#include "mpi_util.hpp"
#include <algorithm>
#include <memory>
#include <new>
#include <omp.h>
#include <vector>

namespace fluidray {

Communicator Communicator::from_fortran(int handle) {
    Communicator c;
    if (handle == -1) return c;
    int initialised = 0, finalised = 0;
    detail::check_mpi(MPI_Initialized(&initialised), "MPI_Initialized");
    detail::check_mpi(MPI_Finalized(&finalised), "MPI_Finalized");
    if (!initialised || finalised)
        throw Error(Stage::Parallel, "a communicator was given but MPI is not initialised "
                                     "(call MPI_Init first, or pass -1 for no MPI)");
    MPI_Comm solver = MPI_Comm_f2c(static_cast<MPI_Fint>(handle));
    if (solver == MPI_COMM_NULL)
        throw Error(Stage::Parallel,
                    "communicator handle " + std::to_string(handle) + " is MPI_COMM_NULL");
    MPI_Comm dup = MPI_COMM_NULL;
    detail::check_mpi(MPI_Comm_dup(solver, &dup),
                      ("MPI_Comm_dup of communicator handle " + std::to_string(handle)).c_str());
    if (dup == MPI_COMM_NULL)
        throw Error(Stage::Parallel,
                    "MPI_Comm_dup of communicator handle " + std::to_string(handle) + " failed");
    c.comm = dup;
    c.mpi = true;
    detail::check_mpi(MPI_Comm_set_errhandler(c.comm, MPI_ERRORS_RETURN),
                      "MPI_Comm_set_errhandler");
    detail::check_mpi(MPI_Comm_rank(c.comm, &c.rank), "MPI_Comm_rank");
    detail::check_mpi(MPI_Comm_size(c.comm, &c.size), "MPI_Comm_size");
    MPI_Comm node = MPI_COMM_NULL;
    detail::check_mpi(
        MPI_Comm_split_type(c.comm, MPI_COMM_TYPE_SHARED, c.rank, MPI_INFO_NULL, &node),
        "MPI_Comm_split_type of the node's ranks");
    detail::check_mpi(MPI_Comm_size(node, &c.node_ranks), "MPI_Comm_size of the node's ranks");
    detail::check_mpi(MPI_Comm_free(&node), "MPI_Comm_free of the node's communicator");
    return c;
}

Communicator& Communicator::operator=(Communicator&& o) noexcept {
    if (this != &o) {
        this->~Communicator();
        comm = std::exchange(o.comm, MPI_COMM_NULL);
        mpi = std::exchange(o.mpi, false);
        rank = std::exchange(o.rank, 0);
        size = std::exchange(o.size, 1);
        node_ranks = std::exchange(o.node_ranks, 1);
    }
    return *this;
}

Communicator::~Communicator() {
    if (!mpi || comm == MPI_COMM_NULL) return;
    // A destructor cannot report: the return codes of these two are deliberately not checked.
    int finalised = 0;
    MPI_Finalized(&finalised);
    if (!finalised) MPI_Comm_free(&comm);
    comm = MPI_COMM_NULL;
    mpi = false;
}

int Communicator::threads(int requested) const {
    if (requested > 0) return requested;
    return std::max(1, omp_get_max_threads() / std::max(1, node_ranks));
}

namespace {

// The lowest failing rank's error on every rank, or nothing when no rank failed.
void agree(const Communicator& comm, const Error* mine) {
    // The lowest failing rank speaks for all: min over (failed ? rank : size).
    const int me = mine != nullptr ? comm.rank : comm.size;
    int first = comm.size;
    detail::check_mpi(MPI_Allreduce(&me, &first, 1, MPI_INT, MPI_MIN, comm.comm),
                      "MPI_Allreduce of a step's outcome");
    if (first == comm.size) return;
    // stage, code, message length, and the rank the error names: an error agreed on before
    // (all_or_none within all_or_none, where every rank throws it) keeps the rank that failed.
    int header[4] = {0, 0, 0, first};
    if (comm.rank == first) {
        header[0] = static_cast<int>(mine->stage()), header[1] = static_cast<int>(mine->code()),
        header[2] = static_cast<int>(mine->message().size());
        if (mine->rank() >= 0) header[3] = mine->rank();
    }
    detail::check_mpi(MPI_Bcast(header, 4, MPI_INT, first, comm.comm),
                      "MPI_Bcast of a failure's stage and code");
    std::string text = comm.rank == first ? mine->message() : std::string(header[2], ' ');
    if (header[2] > 0)
        detail::check_mpi(MPI_Bcast(text.data(), header[2], MPI_CHAR, first, comm.comm),
                          "MPI_Bcast of a failure's message");
    throw Error(static_cast<Stage>(header[0]), static_cast<ErrorCode>(header[1]), text,
                comm.size > 1 ? header[3] : -1);
}

} // namespace

void all_or_none(const Communicator& comm, const std::function<void()>& fn) {
    if (!comm.mpi) {
        fn();
        return;
    }
    std::unique_ptr<Error> failure;
    try {
        fn();
    } catch (const Error& e) {
        failure = std::make_unique<Error>(e);
    } catch (const std::bad_alloc&) {
        failure = std::make_unique<Error>(Stage::Adaptor, ErrorCode::OutOfMemory, "out of memory");
    } catch (const std::exception& e) {
        failure = std::make_unique<Error>(Stage::Adaptor, ErrorCode::Unknown,
                                          std::string("internal error: ") + e.what());
    }
    agree(comm, failure.get());
}

} // namespace fluidray
