// Names of the stages that fluidray::Error reports.
#include "fluidray/error.hpp"

namespace fluidray {

const char* stage_name(Stage s) noexcept {
    switch (s) {
    case Stage::Input:
        return "input";
    case Stage::Grid:
        return "grid";
    case Stage::Boundary:
        return "boundary";
    case Stage::Components:
        return "components";
    case Stage::Smoothing:
        return "smoothing";
    case Stage::Scaling:
        return "scaling";
    case Stage::Kernels:
        return "kernels";
    case Stage::Density:
        return "density";
    case Stage::Render:
        return "render";
    case Stage::IO:
        return "io";
    case Stage::Parallel:
        return "parallel";
    case Stage::Adaptor:
        return "adaptor";
    }
    return "unknown";
}

} // namespace fluidray
