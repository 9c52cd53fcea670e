// The halo of distributed preprocessing: each rank holds copies of the particles that other
// ranks own near its own — the solver's ghosts where it names their owners, topped up with what
// they miss, else copies its neighbours send — and can later refresh per-particle values of
// those copies from their owners (the owners' values are exact).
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
// (frame indices [count, count + halo)), in the arrays of GatheredFrame: first the solver's
// ghosts (when the halo is built from them) at their own indices, count + g for ghost g, so that
// the solver's rows hold frame indices as they are; then the copies other ranks sent, rank by
// rank. Values from rank q arrive in "slots" [recv_begin[q], recv_begin[q] + recv_count[q]):
// first its particles we hold as ghosts, ascending by owner index, then the particles it sent;
// recv_at maps a slot to its frame index.
struct HaloFrame : GatheredFrame {
    std::size_t halo = 0;   // halo copies
    std::size_t ghosts = 0; // of them, the solver's ghosts (copied here, not exchanged)
    // send[q]: owned frame indices whose copies rank q holds, in the order of q's slots.
    std::vector<std::vector<uint32_t>> send;
    std::vector<std::size_t> recv_begin, recv_count;
    std::vector<uint32_t> recv_at;
    // The solver's neighbour rows of the owned particles, viewed where the frame handed to
    // build_halo holds them (empty: not used; that frame must outlive this), with how they were
    // built.
    ArrayView row_offsets, row_indices;
    bool row_half = false, row_self = false;
    double row_radius_h = 0.0;
    double exchange_s = 0.0;     // wall-clock seconds spent building the halo
    uint64_t particle_bytes = 0; // particle data this rank sent building it
    uint64_t index_bytes = 0;    // ghost indices, their checks and cells this rank sent

    // Zero-copy views of the arrays: count owned, ghost_count = halo, and the rows if any.
    ParticleFrame frame() const;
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
    // Some rank has ghosts and every rank that has them names their owners (ghost_owner,
    // ghost_owner_index), so the halo can be built from them; and each rank's ghost_width
    // (length units, 0 unknown).
    bool ghost_owners = false;
    std::vector<double> ghost_width;
};

// Collective. Checks that ranks with particles pass the same arrays and returns the global
// counts, h sum/max and bounds. Throws Error(Stage::Parallel) on every rank when they do not.
GlobalFrameInfo global_frame_info(const ParticleFrame& local, const std::string& attribute,
                                  const Communicator& comm);

// Collective. This rank's owned particles of `local` and copies of every other rank's owned
// particles near them: within `width` (length units) of this rank's owned bounds and of the
// cells its owned particles occupy. With info.ghost_owners the solver's ghosts are the first
// copies: one exchange of indices tells each owner which of its particles a rank holds
// (checked: indices in range, none twice, positions, h and kinds equal to the owner's), and
// owners send only the particles near a rank that its ghosts miss — none to a rank whose
// ghost_width is at least `width`. Without, the ghosts are ignored and
// every copy is sent. `local` holds no periodic images (FrameWithoutImages; `names` gives the
// solver's frame index of each ghost, for messages). The solver's rows of owned particles are
// kept when rows_reach >= 0, the ghosts are used and this rank's
// ghost layer reaches rows_reach (length units): then every particle a row must hold is an
// owned one or a ghost, never a copy that was sent, and the rows are used in place (the halo
// frame keeps the solver's ghost indices). Throws Error on every rank alike.
HaloFrame build_halo(const ParticleFrame& local, const std::string& attribute,
                     const GlobalFrameInfo& info, double width, double rows_reach,
                     const Communicator& comm,
                     const std::function<std::size_t(std::size_t)>& names = nullptr);

// Collective. Refreshes the halo copies from their owners: for every owned frame index f that
// rank q holds a copy of, pack(f, out) writes `bytes` bytes; on rank q, unpack(h, in) receives
// them for its halo frame index h. Bytes are sent as they are (same machine type).
void halo_update(const HaloFrame& halo, std::size_t bytes,
                 const std::function<void(std::size_t, unsigned char*)>& pack,
                 const std::function<void(std::size_t, const unsigned char*)>& unpack,
                 const Communicator& comm);

} // namespace fluidray
