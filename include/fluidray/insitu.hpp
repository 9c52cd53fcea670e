// fluidray/insitu.hpp — the in-situ engine's C++ API: how several ranks build the model.
#pragma once
#include <cstdint>

namespace fluidray {

// How several ranks build the surface model; values match the C ABI's fluidray_distribution.
enum class Distribution : int32_t {
    Auto = 0,  // Halo with several ranks; one rank uses the solver's memory as it is
    Halo = 1,  // per-rank preprocessing with halos, the model all-gathered
    Gather = 2 // every rank gathers all owned particles and preprocesses the full frame
};

} // namespace fluidray
