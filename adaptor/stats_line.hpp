// The per-frame JSON line of <out_dir>/stats.jsonl: the offline renderer's stats fields plus the
// in-situ ones (step, time, gather_s, solver_step_s).
#pragma once
#include "fluidray/model.hpp"
#include "fluidray/render.hpp"
#include <cstdint>
#include <string>

namespace fluidray::detail {

// Everything one line reports.
struct FrameStats {
    int64_t step = 0;
    double time = 0.0;           // simulation time
    double solver_step_s = -1.0; // seconds; < 0 unknown (written as null)
    int ranks = 1;
    int width = 0, height = 0; // pixels
    RenderMode mode = RenderMode::Opaque;
    std::string image; // file name of the frame, "" when none was written
    const PreprocessStats* preprocess = nullptr;
    RenderStats render;
    double gather_particles_s = 0.0;    // allgather of the particles, or halo + model gather
    double gather_pixels_s = 0.0;       // gather of the pixels at rank 0
    const char* distribution = "local"; // "local" (one rank), "halo" or "gather"
    std::size_t halo_particles = 0;     // halo copies on rank 0 ("halo" only)
};

// One line of JSON, without the trailing newline.
std::string stats_line(const FrameStats& stats);

// Appends `line` and a newline to the file at `path` in one write, so a reader never sees half
// a line. Throws Error(Stage::IO).
void append_line(const std::string& path, const std::string& line);

} // namespace fluidray::detail
