// What rank 0 writes into out_dir for one frame: frame_%06d.png (atomically) and a stats.jsonl
// line.
#pragma once
#include "fluidray/insitu.hpp"
#include "fluidray/stats.hpp"
#include <string>

namespace fluidray {

// Writes the frame's image (when settings ask for images) and appends its stats line (when
// they ask for stats), creating out_dir; returns the image's file name, "" when none was
// written. stats.in_situ must be set. Throws Error(Stage::IO).
std::string write_frame_files(const EngineSettings& settings, const Image& image,
                              FrameStats& stats);

// Appends `line` and a newline to the file at `path` in one write, so a reader never sees half
// a line. Throws Error(Stage::IO).
void append_line(const std::string& path, const std::string& line);

} // namespace fluidray
