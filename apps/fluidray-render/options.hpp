// Command line of fluidray-render: every option, its default and its check, parsed into a
// RenderJob. Bad values become one-line UsageErrors.
#pragma once
#include "fluidray/preprocess.hpp"
#include "fluidray/render.hpp"
#include <Eigen/Core>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

namespace fluidray::cli {

// A bad command line; main() prints it as one line and exits with status 2.
struct UsageError : std::runtime_error {
    using std::runtime_error::runtime_error;
};
// Any other failure; one line, exit status 1.
struct RunError : std::runtime_error {
    using std::runtime_error::runtime_error;
};

// Everything one offline render needs, after parsing and checking the options.
struct RenderJob {
    std::string input;
    std::string out;              // PNG; "" = none
    std::string depth_out;        // EXR; "" = none
    std::string stats;            // JSON; "" = none
    std::vector<std::string> obj; // static triangle geometry
    double constant_h = 0.0;      // length units; 0 = from the file
    std::string color_by;         // attribute name; "" = no colour mapping
    // Camera: auto frames the fluid's bounds; otherwise eye (+ target, up).
    std::optional<Eigen::Vector3d> eye, target, up;
    double fov_deg = 45.0;
    bool quiet = false;
    int threads = 0; // 0 = OpenMP default
    PreprocessConfig preprocess;
    RenderConfig render;
};

// Parses argv (argv[0] is the program). Returns false when help was printed (exit 0).
// Throws UsageError on a bad command line.
bool parse_render_args(int argc, char** argv, RenderJob& job);

// Runs the pipeline: read, validate, preprocess, scene, render, write. Throws RunError.
void run(const RenderJob& job);

// `fluidray-render compare A.exr B.exr [--h-avg X | --stats S.json] [--out R.json]`.
int compare_main(int argc, char** argv);

} // namespace fluidray::cli
