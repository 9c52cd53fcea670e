// The checks of the MPI test programs (no Catch2 under mpirun): expect() counts and prints a
// failed check on the rank that saw it; finish() sums the failures over the ranks, finalises MPI
// and gives the program's exit code, so every rank exits alike.
#pragma once
#include <cstdio>
#include <mpi.h>
#include <string>

namespace fluidray::testing {

inline int& failures() {
    static int n = 0;
    return n;
}

inline void expect(bool ok, const std::string& what) {
    if (!ok) {
        ++failures();
        std::fprintf(stderr, "FAILED: %s\n", what.c_str());
    }
}

// Collective over MPI_COMM_WORLD; call instead of MPI_Finalize and return its value from main.
inline int finish() {
    int mine = failures(), any = 0;
    MPI_Allreduce(&mine, &any, 1, MPI_INT, MPI_SUM, MPI_COMM_WORLD);
    MPI_Finalize();
    if (any) std::fprintf(stderr, "%d failed check(s)\n", any);
    return any ? 1 : 0;
}

} // namespace fluidray::testing
