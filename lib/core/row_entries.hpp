// for_each_row_entry: every entry of a frame's neighbour rows with typed reads. The passes over
// all entries (validation, half-list expansion, the halo's renumbering) touch about 100 per
// particle, so they read the index array as its own type instead of converting element by
// element.
#pragma once
#include "fluidray/frame.hpp"
#include <cstdint>

namespace fluidray::detail {

// Calls fn(i, k, j) for entry k (index j) of every owned row i, rows in order. The indices
// must be int32 or int64 (validate() refuses other types).
template <class Fn> void for_each_row_entry(const ParticleFrame& f, Fn&& fn) {
    const auto run = [&](auto index_type) {
        using Index = decltype(index_type);
        const char* data = static_cast<const char*>(f.neighbour_indices.data);
        const std::ptrdiff_t stride = f.neighbour_indices.element_stride();
        for (std::size_t i = 0; i < f.count; ++i) {
            const int64_t b = f.neighbour_offsets.get_int(i),
                          e = f.neighbour_offsets.get_int(i + 1);
            for (int64_t k = b; k < e; ++k)
                fn(i, k, static_cast<int64_t>(*reinterpret_cast<const Index*>(data + k * stride)));
        }
    };
    if (f.neighbour_indices.type == ScalarType::Int64)
        run(int64_t{});
    else
        run(int32_t{});
}

} // namespace fluidray::detail
