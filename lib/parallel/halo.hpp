// Halo exchange for distributed preprocessing: each rank receives copies of the particles that
// other ranks own within a halo width of its own particles' bounds, and can later refresh
// per-particle values of those copies from their owners (the owners' values are exact).
#pragma once
#include "communicator.hpp"
#include "distributed.hpp"
#include "fluidray/frame.hpp"
#include <Eigen/Core>
#include <cstdint>
#include <functional>
#include <string>
#include <vector>

namespace fluidray {

// This rank's owned particles (count, frame indices [0, count)) followed by its halo copies
// (frame indices [count, count + halo)), in the arrays of GatheredFrame.
struct HaloFrame : GatheredFrame {
    std::size_t halo = 0; // halo copies
    // send[q]: owned frame indices whose copies rank q holds, ascending; recv_begin[q]: where
    // the copies from rank q start among this rank's halo (frame index count + recv_begin[q]).
    std::vector<std::vector<uint32_t>> send;
    std::vector<std::size_t> recv_begin, recv_count;
    double exchange_s = 0.0; // wall-clock seconds spent building the halo

    // Zero-copy views of the arrays: count owned, ghost_count = halo.
    ParticleFrame frame() const {
        ParticleFrame f = GatheredFrame::frame();
        f.ghost_count = halo;
        return f;
    }
};

// What the distributed frame looks like over all ranks, agreed collectively.
struct GlobalFrameInfo {
    std::size_t particles = 0;            // owned particles over all ranks
    std::vector<std::size_t> rank_counts; // owned particles of each rank
    double h_sum = 0.0, h_max = 0.0;      // over all owned particles
    Eigen::Vector3d lo, hi;               // bounds of all owned positions
    bool has_velocity = false, has_h = false, has_kind = false, has_attribute = false;
    int attribute_components = 1;
    double constant_h = 0.0;
};

// Collective. Checks that ranks with particles pass the same arrays and returns the global
// counts, h sum/max and bounds. Throws Error(Stage::Parallel) on every rank when they do not.
GlobalFrameInfo global_frame_info(const ParticleFrame& local, const std::string& attribute,
                                  const Communicator& comm);

// Collective. Copies this rank's owned particles (the solver's ghosts are not used) and
// receives from every other rank its owned particles lying within `width` (length units) of
// this rank's owned bounds.
HaloFrame build_halo(const ParticleFrame& local, const std::string& attribute,
                     const GlobalFrameInfo& info, double width, const Communicator& comm);

// Collective. Refreshes the halo copies from their owners: for every owned frame index f that
// rank q holds a copy of, pack(f, out) writes `bytes` bytes; on rank q, unpack(h, in) receives
// them for its halo frame index h (owned + k). Bytes are sent as they are (same machine type).
void halo_update(const HaloFrame& halo, std::size_t bytes,
                 const std::function<void(std::size_t, unsigned char*)>& pack,
                 const std::function<void(std::size_t, const unsigned char*)>& unpack,
                 const Communicator& comm);

} // namespace fluidray
