// Sort-last compositing by depth: a reduce-scatter over row tiles, then a gather at the root.
#include "composite.hpp"
#include "core/timing.hpp"
#include "mpi_util.hpp"
#include <algorithm>
#include <cmath>
#include <cstring>
#include <limits>

namespace fluidray::detail {

RowTile row_tile(int height, int ranks, int rank) {
    const int base = height / ranks, extra = height % ranks;
    return {rank * base + std::min(rank, extra), base + (rank < extra ? 1 : 0)};
}

namespace {

// Pixel counts of every rank's tile, for the reduce-scatter and the gather.
std::vector<int> tile_pixels(int width, int height, int ranks) {
    std::vector<int> counts(static_cast<std::size_t>(ranks));
    for (int r = 0; r < ranks; ++r) {
        const long long n = static_cast<long long>(row_tile(height, ranks, r).count) * width;
        if (n > std::numeric_limits<int>::max()) parallel_fail("an image tile of more than 2^31 pixels");
        counts[static_cast<std::size_t>(r)] = static_cast<int>(n);
    }
    return counts;
}

// The 64-bit key of a pixel: depth bits (clamped to >= +0, so -0 and rounding below zero do not
// sort above +inf) in the high word, RGBA in the low one.
uint64_t nearest_key(float depth, const uint8_t* rgba) {
    const float d = depth > 0.0f ? depth : 0.0f; // also maps NaN to 0: never produced, never lost
    uint32_t bits = 0, colour = 0;
    std::memcpy(&bits, &d, 4);
    std::memcpy(&colour, rgba, 4);
    return (static_cast<uint64_t>(bits) << 32) | colour;
}

// The reduce-scatter then the gather, for any element type and operation.
template <class T>
std::vector<T> reduce_tiles(const std::vector<T>& local, int width, int height, MPI_Datatype type,
                            MPI_Op op, const Communicator& comm, int root, CompositeStats* stats) {
    const std::vector<int> counts = tile_pixels(width, height, comm.size);
    std::vector<T> tile(static_cast<std::size_t>(counts[static_cast<std::size_t>(comm.rank)]));
    check_mpi(MPI_Reduce_scatter(local.data(), tile.data(), counts.data(), type, op, comm.comm),
              "MPI_Reduce_scatter of the image tiles");
    const std::vector<int> displ = displacements(counts);
    std::vector<T> all(comm.rank == root ? local.size() : 0);
    check_mpi(MPI_Gatherv(tile.data(), static_cast<int>(tile.size()), type, all.data(),
                          counts.data(), displ.data(), type, root, comm.comm),
              "MPI_Gatherv of the image tiles");
    if (stats) {
        stats->reduce_bytes = static_cast<uint64_t>(
            static_cast<double>(local.size() * sizeof(T)) * (comm.size - 1) / comm.size);
        stats->gather_bytes = comm.rank == root ? 0 : tile.size() * sizeof(T);
    }
    return all;
}

// A fragment of one pixel on the wire to its tile's owner.
struct PixelFragment {
    uint32_t pixel; // index within the tile
    Fragment f;
};
static_assert(sizeof(PixelFragment) == 24, "PixelFragment is sent as 24 bytes");

// Byte counts of a variable all-to-all, checked against MPI's int counts.
std::vector<int> byte_counts(const std::vector<std::size_t>& records) {
    std::vector<int> b(records.size());
    for (std::size_t r = 0; r < records.size(); ++r) {
        const std::size_t n = records[r] * sizeof(PixelFragment);
        if (n > static_cast<std::size_t>(std::numeric_limits<int>::max()))
            parallel_fail("composite_over: more than 2^31 bytes of fragments for one rank");
        b[r] = static_cast<int>(n);
    }
    return b;
}

// Every rank's contributing fragments of this rank's tile (the all-to-all).
std::vector<PixelFragment> exchange_fragments(const std::vector<Fragment>& local, int width,
                                              int height, const Communicator& comm,
                                              CompositeStats* stats) {
    const auto k = static_cast<std::size_t>(comm.size);
    std::vector<std::vector<PixelFragment>> out(k);
    for (int r = 0; r < comm.size; ++r) {
        const RowTile t = row_tile(height, comm.size, r);
        const std::size_t first = static_cast<std::size_t>(t.first) * width;
        const std::size_t n = static_cast<std::size_t>(t.count) * width;
        for (std::size_t i = 0; i < n; ++i)
            if (local[first + i].depth < std::numeric_limits<float>::infinity())
                out[static_cast<std::size_t>(r)].push_back({static_cast<uint32_t>(i), local[first + i]});
    }
    std::vector<std::size_t> send_records(k);
    std::vector<PixelFragment> send;
    for (std::size_t r = 0; r < k; ++r) {
        send_records[r] = out[r].size();
        send.insert(send.end(), out[r].begin(), out[r].end());
    }
    const std::vector<int> send_bytes = byte_counts(send_records);
    std::vector<int> recv_bytes(k);
    check_mpi(MPI_Alltoall(send_bytes.data(), 1, MPI_INT, recv_bytes.data(), 1, MPI_INT, comm.comm),
              "MPI_Alltoall of the fragment counts");
    const std::vector<int> sd = displacements(send_bytes), rd = displacements(recv_bytes);
    std::vector<PixelFragment> recv(static_cast<std::size_t>(rd.back() + recv_bytes.back()) /
                                    sizeof(PixelFragment));
    check_mpi(MPI_Alltoallv(send.data(), send_bytes.data(), sd.data(), MPI_BYTE, recv.data(),
                            recv_bytes.data(), rd.data(), MPI_BYTE, comm.comm),
              "MPI_Alltoallv of the fragments");
    if (stats)
        stats->reduce_bytes = (send.size() - send_records[static_cast<std::size_t>(comm.rank)]) *
                              sizeof(PixelFragment);
    return recv;
}

} // namespace

bool in_front(const Fragment& a, const Fragment& b) {
    if (a.depth != b.depth) return a.depth < b.depth;
    for (int c = 0; c < 3; ++c)
        if (a.colour[c] != b.colour[c]) return a.colour[c] < b.colour[c];
    return a.transmittance < b.transmittance;
}

Fragment blend_front_to_back(std::vector<Fragment>& fragments) {
    std::sort(fragments.begin(), fragments.end(), in_front);
    Fragment acc{std::numeric_limits<float>::infinity(), {0.0f, 0.0f, 0.0f}, 1.0f};
    if (!fragments.empty()) acc.depth = fragments.front().depth;
    for (const Fragment& f : fragments) {
        for (int c = 0; c < 3; ++c) acc.colour[c] += acc.transmittance * f.colour[c];
        acc.transmittance *= f.transmittance;
    }
    return acc;
}

Image composite_nearest(const Image& local, const Communicator& comm, int root,
                        CompositeStats* stats) {
    Stopwatch watch;
    const std::size_t n = static_cast<std::size_t>(local.width) * local.height;
    if (local.rgba.size() != 4 * n || local.depth.size() != n)
        parallel_fail("composite_nearest: the image has no depth or a wrong size");
    std::vector<uint64_t> keys(n);
    for (std::size_t i = 0; i < n; ++i) keys[i] = nearest_key(local.depth[i], &local.rgba[4 * i]);
    Image out;
    if (!comm.parallel()) {
        out = local;
    } else {
        const std::vector<uint64_t> all = reduce_tiles(keys, local.width, local.height,
                                                       MPI_UINT64_T, MPI_MIN, comm, root, stats);
        if (comm.rank == root) {
            out.width = local.width;
            out.height = local.height;
            out.rgba.resize(4 * n);
            out.depth.resize(n);
            for (std::size_t i = 0; i < n; ++i) {
                const uint32_t bits = static_cast<uint32_t>(all[i] >> 32);
                const uint32_t colour = static_cast<uint32_t>(all[i]);
                std::memcpy(&out.depth[i], &bits, 4);
                std::memcpy(&out.rgba[4 * i], &colour, 4);
            }
        }
    }
    if (stats) stats->composite_s = watch.seconds();
    return out;
}

std::vector<Fragment> composite_over(const std::vector<Fragment>& local, int width, int height,
                                     const Communicator& comm, int root, CompositeStats* stats) {
    Stopwatch watch;
    if (local.size() != static_cast<std::size_t>(width) * height)
        parallel_fail("composite_over: the fragments are not width x height");
    std::vector<Fragment> out;
    if (!comm.parallel()) {
        out = local;
    } else {
        std::vector<PixelFragment> mine = exchange_fragments(local, width, height, comm, stats);
        // Blend every pixel of this rank's tile; records of one pixel sorted together.
        std::sort(mine.begin(), mine.end(), [](const PixelFragment& a, const PixelFragment& b) {
            return a.pixel != b.pixel ? a.pixel < b.pixel : in_front(a.f, b.f);
        });
        const RowTile t = row_tile(height, comm.size, comm.rank);
        std::vector<Fragment> tile(static_cast<std::size_t>(t.count) * width,
                                   Fragment{std::numeric_limits<float>::infinity(), {0, 0, 0}, 1});
        std::vector<Fragment> px;
        for (std::size_t i = 0; i < mine.size();) {
            px.clear();
            const uint32_t p = mine[i].pixel;
            for (; i < mine.size() && mine[i].pixel == p; ++i) px.push_back(mine[i].f);
            if (p >= tile.size()) parallel_fail("composite_over: a fragment outside the tile");
            tile[p] = blend_front_to_back(px);
        }
        const std::vector<int> counts = tile_pixels(width, height, comm.size);
        std::vector<int> floats(counts.size());
        for (std::size_t r = 0; r < counts.size(); ++r) floats[r] = 5 * counts[r];
        const std::vector<int> displ = displacements(floats);
        out.resize(comm.rank == root ? local.size() : 0);
        check_mpi(MPI_Gatherv(tile.data(), 5 * static_cast<int>(tile.size()), MPI_FLOAT, out.data(),
                              floats.data(), displ.data(), MPI_FLOAT, root, comm.comm),
                  "MPI_Gatherv of the fragment tiles");
        if (stats) stats->gather_bytes = comm.rank == root ? 0 : tile.size() * sizeof(Fragment);
    }
    if (stats) stats->composite_s = watch.seconds();
    return out;
}

} // namespace fluidray::detail
