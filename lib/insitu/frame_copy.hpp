// What an asynchronous frame keeps of the solver's memory: the arrays the model needs, packed,
// so that fluidray_execute can return before the frame is built.
#pragma once
#include "fluidray/frame.hpp"
#include <cstdint>
#include <string>
#include <vector>

namespace fluidray {

// A copy of a ParticleFrame: positions, velocities, smoothing lengths and kinds of the owned
// and ghost particles, the attribute `color_by` only (the model carries one) or, with
// `all_attributes`, every attribute (the engine keeps them for re-renders), the owned rows of
// the neighbour lists as int64 with offsets from 0 (and how they were built), and the ghosts'
// owners, periodic flags and layer width. `frame` views the vectors; the object must not be
// copied (it is neither copyable nor movable).
struct FrameCopy {
    FrameCopy(const ParticleFrame& source, const std::string& color_by,
              bool all_attributes = false);
    FrameCopy(const FrameCopy&) = delete;
    FrameCopy& operator=(const FrameCopy&) = delete;

    ParticleFrame frame;
    std::size_t bytes = 0; // copied

  private:
    std::vector<unsigned char> position_, velocity_, h_, kind_;
    std::vector<std::vector<unsigned char>> attributes_;
    std::vector<unsigned char> ghost_owner_, ghost_owner_index_, ghost_periodic_, particle_id_;
    std::vector<int64_t> offsets_, indices_;
};

} // namespace fluidray
