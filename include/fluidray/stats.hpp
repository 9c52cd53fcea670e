// fluidray/stats.hpp — the one stats writer: the offline renderer's stats.json and the in-situ
// stats.jsonl line are the same JSON object with the same field names and shapes; each path
// adds its own section of fields (docs/CLI.md, docs/ABI.md).
#pragma once
#include "fluidray/model.hpp"
#include "fluidray/render.hpp"
#include <cstdint>
#include <optional>
#include <string>

namespace fluidray {

// What one rendered frame reports.
struct FrameStats {
    const SurfaceModel* model = nullptr; // particles, preprocess_s, scaling_fit, h_avg, iso
    RenderStats render;                  // counters over all ranks; render_s the slowest rank's
    double scene_s = 0.0;                // building the Embree scene, seconds
    int width = 0, height = 0;           // pixels
    RenderMode mode = RenderMode::Opaque;
    bool reference = false;
    int threads = 0;      // OpenMP threads per rank
    std::string color_by; // "" = none
    std::optional<Camera> camera;

    // The in-situ path's fields (stats.jsonl).
    struct InSitu {
        int64_t step = 0;
        double time = 0.0;
        double solver_step_s = -1.0; // < 0 unknown (written as null)
        int ranks = 1;
        // "local" (one rank), "halo", "gather" or "root" (a small frame at rank 0)
        std::string distribution = "local";
        std::size_t halo_particles = 0;     // written with "halo" only, as the next ones
        std::size_t solver_ghosts = 0;      // of them, the solver's ghosts (not exchanged)
        bool solver_rows = false;           // the solver's neighbour rows were used
        uint64_t particle_bytes = 0, index_bytes = 0, refresh_bytes = 0; // sent, all ranks
        double gather_particles_s = 0.0;    // the particle allgather, or halo + model gather
        double gather_pixels_s = 0.0;       // the pixel gather at rank 0
        std::string image;                  // file name of the frame; "" = none written
        double blocked_s = -1.0; // the solver's wall time in fluidray_execute; < 0: none (a
                                 // re-render, written as null)
        bool async = false;      // the frame ran on the background thread
    };
    std::optional<InSitu> in_situ;

    // The offline path's fields (stats.json).
    struct Offline {
        std::string input, out, depth_out; // files; "" = none
        double read_s = 0.0, write_s = 0.0, total_s = 0.0;
    };
    std::optional<Offline> offline;
};

// The stats as one JSON object; indent < 0: one line (stats.jsonl), else pretty with it.
std::string stats_json(const FrameStats& stats, int indent = -1);

} // namespace fluidray
