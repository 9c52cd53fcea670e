// Small helpers shared by the MPI code: errors of the parallel stage, MPI return codes, and
// displacements of variable-count collectives, and the all-to-all of vectors.
#pragma once
#include "communicator.hpp"
#include "fluidray/error.hpp"
#include <cstring>
#include <limits>
#include <string>
#include <vector>

namespace fluidray::detail {

[[noreturn]] inline void parallel_fail(const std::string& message) {
    throw Error(Stage::Parallel, message);
}

// Throws Error(Stage::Parallel) naming the call when an MPI call did not succeed.
inline void check_mpi(int rc, const char* what) {
    if (rc != MPI_SUCCESS)
        parallel_fail(std::string(what) + " failed (MPI error " + std::to_string(rc) + ")");
}

// Exclusive prefix sums of counts, checked against MPI's int displacements.
inline std::vector<int> displacements(const std::vector<int>& counts) {
    std::vector<int> d(counts.size(), 0);
    long long total = 0;
    for (std::size_t r = 0; r < counts.size(); ++r) {
        d[r] = static_cast<int>(total);
        total += counts[r];
        if (total > std::numeric_limits<int>::max())
            parallel_fail("a collective of more than 2^31 values");
    }
    return d;
}

// A count of bytes for one MPI call, which carries at most 2^31 - 1.
inline int exchange_count(std::size_t v, const char* what) {
    if (v > static_cast<std::size_t>(std::numeric_limits<int>::max()))
        parallel_fail(std::string(what) + ": more values than one MPI call can carry");
    return static_cast<int>(v);
}

// Sends out[q] to every rank q; returns what each rank sent this one (MPI_Alltoallv of bytes).
template <class T>
std::vector<std::vector<T>> exchange(const std::vector<std::vector<T>>& out,
                                     const Communicator& comm, const char* what) {
    if (!comm.parallel()) return out;
    const int size = comm.size;
    std::vector<int> sc(static_cast<std::size_t>(size)), rc(static_cast<std::size_t>(size));
    std::size_t total = 0;
    for (int q = 0; q < size; ++q) {
        sc[static_cast<std::size_t>(q)] =
            exchange_count(out[static_cast<std::size_t>(q)].size() * sizeof(T), what);
        total += out[static_cast<std::size_t>(q)].size();
    }
    check_mpi(MPI_Alltoall(sc.data(), 1, MPI_INT, rc.data(), 1, MPI_INT, comm.comm), what);
    std::vector<T> flat;
    flat.reserve(total);
    for (const auto& v : out)
        flat.insert(flat.end(), v.begin(), v.end());
    const std::vector<int> sd = displacements(sc), rd = displacements(rc);
    std::vector<unsigned char> in(static_cast<std::size_t>(rd.back() + rc.back()));
    check_mpi(MPI_Alltoallv(flat.data(), sc.data(), sd.data(), MPI_BYTE, in.data(), rc.data(),
                            rd.data(), MPI_BYTE, comm.comm),
              what);
    std::vector<std::vector<T>> got(static_cast<std::size_t>(size));
    for (int q = 0; q < size; ++q) {
        auto& g = got[static_cast<std::size_t>(q)];
        g.resize(static_cast<std::size_t>(rc[static_cast<std::size_t>(q)]) / sizeof(T));
        if (!g.empty())
            std::memcpy(static_cast<void*>(g.data()), in.data() + rd[static_cast<std::size_t>(q)],
                        g.size() * sizeof(T));
    }
    return got;
}

} // namespace fluidray::detail
