// Fortran-handle conversion and the failure agreement over a communicator.
#include "communicator.hpp"
#include "fluidray/error.hpp"
#include <algorithm>
#include <new>
#include <omp.h>
#include <vector>

namespace fluidray {

Communicator Communicator::from_fortran(int handle) {
    Communicator c;
    if (handle == -1) return c;
    int initialised = 0, finalised = 0;
    MPI_Initialized(&initialised);
    MPI_Finalized(&finalised);
    if (!initialised || finalised)
        throw Error(Stage::Parallel, "a communicator was given but MPI is not initialised "
                                     "(call MPI_Init first, or pass -1 for no MPI)");
    MPI_Comm solver = MPI_Comm_f2c(static_cast<MPI_Fint>(handle));
    if (solver == MPI_COMM_NULL)
        throw Error(Stage::Parallel,
                    "communicator handle " + std::to_string(handle) + " is MPI_COMM_NULL");
    MPI_Comm dup = MPI_COMM_NULL;
    if (MPI_Comm_dup(solver, &dup) != MPI_SUCCESS || dup == MPI_COMM_NULL)
        throw Error(Stage::Parallel,
                    "MPI_Comm_dup of communicator handle " + std::to_string(handle) + " failed");
    c.comm = dup;
    c.mpi = true;
    MPI_Comm_set_errhandler(c.comm, MPI_ERRORS_RETURN);
    MPI_Comm_rank(c.comm, &c.rank);
    MPI_Comm_size(c.comm, &c.size);
    MPI_Comm node = MPI_COMM_NULL;
    if (MPI_Comm_split_type(c.comm, MPI_COMM_TYPE_SHARED, c.rank, MPI_INFO_NULL, &node) ==
            MPI_SUCCESS &&
        node != MPI_COMM_NULL) {
        MPI_Comm_size(node, &c.node_ranks);
        MPI_Comm_free(&node);
    }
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

bool agree(const Communicator& comm, bool ok, int& code, std::string& message) {
    if (!comm.mpi) return ok;
    // The lowest failing rank speaks for all: min over (ok ? size : rank).
    const int mine = ok ? comm.size : comm.rank;
    int first = comm.size;
    if (MPI_Allreduce(&mine, &first, 1, MPI_INT, MPI_MIN, comm.comm) != MPI_SUCCESS)
        throw Error(Stage::Parallel, "MPI_Allreduce failed while agreeing on a frame's status");
    if (first == comm.size) return true;
    int header[2] = {code, static_cast<int>(message.size())};
    MPI_Bcast(header, 2, MPI_INT, first, comm.comm);
    std::vector<char> text(static_cast<std::size_t>(header[1]));
    if (comm.rank == first) text.assign(message.begin(), message.end());
    if (header[1] > 0) MPI_Bcast(text.data(), header[1], MPI_CHAR, first, comm.comm);
    code = header[0];
    message.assign(text.begin(), text.end());
    if (comm.size > 1) message = "rank " + std::to_string(first) + ": " + message;
    return false;
}

void all_or_none(const Communicator& comm, const std::function<void()>& fn) {
    if (!comm.mpi) {
        fn();
        return;
    }
    constexpr int out_of_memory = -1, other = -2;
    int code = 0;
    std::string message;
    bool ok = true;
    try {
        fn();
    } catch (const Error& e) {
        ok = false;
        code = static_cast<int>(e.stage());
        message = e.what();
        const std::string prefix = std::string(stage_name(e.stage())) + ": ";
        if (message.compare(0, prefix.size(), prefix) == 0) message.erase(0, prefix.size());
    } catch (const std::bad_alloc&) {
        ok = false;
        code = out_of_memory;
        message = "out of memory";
    } catch (const std::exception& e) {
        ok = false;
        code = other;
        message = std::string("internal error: ") + e.what();
    }
    if (agree(comm, ok, code, message)) return;
    if (code == out_of_memory) throw std::bad_alloc();
    throw Error(code >= 0 ? static_cast<Stage>(code) : Stage::Parallel, message);
}

} // namespace fluidray
