// Ghosts by global id (docs/DISTRIBUTION.md, "Ghosts by global id"): many particle codes know
// each ghost's global id (a tag) but not its index on the owner's rank. With particle_id on
// every rank that owns particles, the owner rank and owner index of every ghost are resolved
// here, in one directory exchange, so that the halo is built from the solver's ghosts exactly
// as with ghost_owner / ghost_owner_index (halo.hpp, build_halo).
#pragma once
#include "communicator.hpp"
#include "fluidray/frame.hpp"
#include <cstddef>
#include <cstdint>
#include <functional>
#include <vector>

namespace fluidray {

class GhostOwnersFromIds {
  public:
    // Collective. Resolves when some rank has ghosts with particle_id and no ghost_owner, and
    // every rank that owns particles passes particle_id; otherwise frame() is `local` as it is.
    // Each id has a home rank (a hash of the id): owners register (id, index) there in a
    // libcuckoo table, holders ask the homes of their ghosts' ids. `local` holds no periodic
    // images (FrameWithoutImages); `names` gives the solver's frame index of each ghost, for
    // messages. Throws Error(Stage::Input) on every rank alike, naming the rank and the
    // particle: an id owned twice (on one rank or two), a ghost whose id no rank owns, two
    // ghosts with one id, a ghost with an id of its own rank's owned particles.
    GhostOwnersFromIds(const ParticleFrame& local, const Communicator& comm,
                       const std::function<std::size_t(std::size_t)>& names = nullptr);
    GhostOwnersFromIds(const GhostOwnersFromIds&) = delete;
    GhostOwnersFromIds& operator=(const GhostOwnersFromIds&) = delete;

    // `local`, with ghost_owner / ghost_owner_index viewing the resolved owners when resolved()
    // (this object must outlive it).
    const ParticleFrame& frame() const { return frame_; }
    // Collective outcome, the same on every rank: the owners were resolved from the ids.
    bool resolved() const { return resolved_; }
    // Bytes of ids and answers this rank sent.
    uint64_t bytes() const { return bytes_; }

  private:
    void resolve(const ParticleFrame& local, const Communicator& comm,
                 const std::function<std::size_t(std::size_t)>& names);

    ParticleFrame frame_;
    std::vector<int32_t> owner_, owner_index_;
    bool resolved_ = false;
    uint64_t bytes_ = 0;
};

} // namespace fluidray
