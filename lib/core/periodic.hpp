// FrameWithoutImages: the frame preprocessing works on when the solver's ghosts include
// periodic images. The images are left out, so a periodic face is closed (the fluid ends
// there), the same at every rank count: fluidray's own halo never holds images (docs/ABI.md,
// "Ghosts and neighbour lists"). The one place both the one-rank and the distributed
// preprocessing take this decision.
#pragma once
#include "fluidray/frame.hpp"
#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

namespace fluidray {

class FrameWithoutImages {
  public:
    // `frame` must have passed validate(). Without a ghost marked in ghost_periodic, frame()
    // is `frame` itself (zero copy; it views the same memory, which must outlive this).
    // Otherwise frame() holds copies: the owned particles at their indices, then the other
    // ghosts in their order, every array of the same element type (bit for bit), the colour
    // attribute `attribute` only ("" = none), ghost_periodic absent, and the rows without the
    // images (Int64 offsets, Int32 indices remapped; half, self and radius kept); particle_id
    // packed like the other arrays.
    //
    // every_ghost_an_image: leave out every ghost, marked or not, as at one rank, where a ghost
    // can only be another copy of an owned particle (a ghost of another rank's particle has an
    // owner in the communicator): so one rank closes a periodic face the solver did not mark,
    // as several ranks do (docs/DISTRIBUTION.md, "Periodic images").
    FrameWithoutImages(const ParticleFrame& frame, const std::string& attribute,
                       bool every_ghost_an_image = false);
    FrameWithoutImages(const FrameWithoutImages&) = delete;
    FrameWithoutImages& operator=(const FrameWithoutImages&) = delete;
    FrameWithoutImages(FrameWithoutImages&&) = default; // vectors keep their storage

    const ParticleFrame& frame() const { return frame_; }
    // Periodic images left out.
    std::size_t dropped() const { return dropped_; }
    // The input frame index of ghost g of frame() (frame index frame().count + g).
    std::size_t input_ghost(std::size_t g) const {
        return dropped_ == 0 ? frame_.count + g : kept_[g];
    }

  private:
    ParticleFrame frame_;
    std::size_t dropped_ = 0;
    std::vector<uint32_t> kept_; // input indices of the ghosts kept (when any were dropped)
    std::vector<unsigned char> position_, velocity_, h_, kind_, attribute_, owner_, owner_index_,
        id_;
    std::vector<int64_t> offsets_;
    std::vector<int32_t> indices_;
};

} // namespace fluidray
