// Small helpers shared by the MPI code: errors of the parallel stage, MPI return codes, and
// displacements of variable-count collectives.
#pragma once
#include "communicator.hpp"
#include "fluidray/error.hpp"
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

} // namespace fluidray::detail
