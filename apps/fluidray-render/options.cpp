// fluidray-render's options (CLI11): names and defaults follow SPEC "Offline command line";
// the extra knobs (--obj, --iso, --step, ...) are listed under "Advanced" in --help.
#include "options.hpp"
#include "fluidray/names.hpp"
#include <CLI/CLI.hpp>
#include <cctype>
#include <charconv>
#include <cmath>
#include <iostream>
#include <sstream>

namespace fluidray::cli {

namespace {

bool parse_double(std::string s, double& out) {
    while (!s.empty() && s.front() == ' ')
        s.erase(s.begin());
    while (!s.empty() && s.back() == ' ')
        s.pop_back();
    if (!s.empty() && s.front() == '+') s.erase(s.begin());
    if (s.empty()) return false;
    const auto r = std::from_chars(s.data(), s.data() + s.size(), out);
    return r.ec == std::errc() && r.ptr == s.data() + s.size() && std::isfinite(out);
}

// "a,b,c" -> n finite numbers.
std::vector<double> parse_list(const std::string& option, const std::string& text, std::size_t n) {
    std::vector<double> v;
    std::stringstream ss(text);
    std::string item;
    while (std::getline(ss, item, ',')) {
        double x;
        if (!parse_double(item, x)) {
            v.clear();
            break;
        }
        v.push_back(x);
    }
    if (v.size() != n || (!text.empty() && text.back() == ',')) {
        static const char* const shapes[] = {"", "a", "a,b", "x,y,z"};
        throw UsageError(option + " expects " + shapes[n] + " (" + std::to_string(n) +
                         " finite numbers separated by commas), got '" + text + "'");
    }
    return v;
}

Eigen::Vector3d vec3(const std::string& option, const std::string& text) {
    const auto v = parse_list(option, text, 3);
    return {v[0], v[1], v[2]};
}

void positive(const std::string& option, double v) {
    if (!(v > 0.0) || !std::isfinite(v))
        throw UsageError(option + " must be a positive number, got " + CLI::detail::to_string(v));
}

} // namespace

bool parse_render_args(int argc, char** argv, RenderJob& job) {
    CLI::App app{"fluidray-render: direct ray tracing of a particle fluid's free surface "
                 "(anisotropic kernels, no mesh) from a particle file.",
                 "fluidray-render"};
    app.footer(
        "INPUT formats: .vtk (legacy ASCII/BINARY, POLYDATA or UNSTRUCTURED_GRID, "
        "SCALARS/VECTORS/\n"
        "FIELD point data), .ply (vertex element), .csv (header line). Arrays by name, any case:\n"
        "velocity|vel|v (or vx,vy,vz), h|smoothing_length|hsml, kind (0 inner, 1 isolated,\n"
        "2 wall, 3 free surface); every array (vectors by magnitude) can be used by --color-by.\n"
        "--h or --particle-radius override an h stored in the file.\n"
        "Without --out, --depth-out and --stats the image goes to <INPUT stem>.png.\n"
        "Errors: one line on stderr, exit status 2 (bad command line) or 1 (bad input / failure);\n"
        "no output file is written then.\n\n"
        "Depth error of one render against another (e.g. --reference):\n"
        "  fluidray-render compare A.exr B.exr [--h-avg X | --stats A_stats.json] [--out R.json]\n"
        "prints JSON {median, p99, max, mismatch_fraction, both_hit, h_avg}; errors in units of "
        "h_avg.");

    std::string mode = "opaque", camera = "auto", colormap = "viridis";
    std::string eye, target, up, range;
    double h = 0.0, radius = 0.0;
    int width = 1920, height = 1080;
    app.add_option("INPUT", job.input, "particle file (.vtk, .ply, .csv)")->required();
    app.add_option("--width", width, "image width in pixels (default 1920)");
    app.add_option("--height", height, "image height in pixels (default 1080)");
    app.add_option("--mode", mode,
                   "opaque | shadows (opaque + hard shadows) | ao (shadows + ambient occlusion) | "
                   "transparent (default opaque)");
    app.add_option("--camera", camera, "auto: frame the fluid's bounds (default); or give --eye");
    app.add_option("--eye", eye, "camera position x,y,z (world units)");
    app.add_option("--target", target, "point looked at x,y,z (default: centre of the fluid)");
    app.add_option("--up", up, "up direction x,y,z (default 0,1,0)");
    app.add_option("--fov", job.fov_deg, "vertical field of view in degrees (default 45)");
    app.add_option("--color-by", job.color_by,
                   "colour-map this particle attribute (file name of the array)");
    app.add_option("--colormap", colormap, "viridis | coolwarm | greyscale (default viridis)");
    app.add_option("--range", range,
                   "value range a,b of the colour map (default: the attribute's min,max)");
    app.add_flag("--reference", job.render.reference,
                 "reference quality: every kernel, no culling, step 0.005 h_avg, 40 "
                 "bisections in double (slow; for error measurement)");
    app.add_option("--tolerance", job.render.tolerance,
                   "depth error bound in units of h_avg (p99 against --reference): picks the "
                   "cheapest step, bisections, culling and precision that meet it, reported "
                   "in --stats (default: off, the settings below)");
    app.add_option("--out", job.out, "RGBA8 image, PNG");
    app.add_option("--depth-out", job.depth_out,
                   "float depth image, EXR (ray distance, +inf for misses)");
    app.add_option("--stats", job.stats, "timings and counters, JSON");
    app.add_option("--threads", job.threads, "worker threads (default: all cores)");
    app.add_flag("--quiet", job.quiet, "no progress bar");
    app.add_option("--h", h, "constant smoothing length h (world units)");
    app.add_option("--particle-radius", radius, "SPH particle radius r; sets h = 5 r");
    const std::string adv = "Advanced";
    app.add_option("--obj", job.obj, "static triangle geometry, Wavefront OBJ (repeatable)")
        ->group(adv);
    app.add_option("--iso", job.preprocess.iso, "iso value of the field (default 0.2)")->group(adv);
    app.add_option("--step", job.render.step, "ray sampling step in units of h_avg (default 0.1)")
        ->group(adv);
    app.add_option("--bisections", job.render.bisection_iterations,
                   "bisection steps per hit (default 8)")
        ->group(adv);
    bool no_culling = false, no_skipping = false, no_fast_occlusion = false;
    app.add_flag("--no-offset-culling", no_culling, "disable offset culling of the first pass")
        ->group(adv);
    app.add_flag("--no-interval-skipping", no_skipping, "do not skip merged inner-sphere intervals")
        ->group(adv);
    app.add_flag("--no-occlusion-fast-path", no_fast_occlusion,
                 "secondary rays take the full surface test")
        ->group(adv);
    app.add_option("--ao-samples", job.render.ao_samples,
                   "ambient-occlusion rays per hit (default 16)")
        ->group(adv);
    app.add_option("--absorption", job.render.absorption,
                   "transparent: absorption per h_avg (default 0.5)")
        ->group(adv);
    app.add_option("--seed", job.render.seed, "seed of the AO sample sequence (default 7)")
        ->group(adv);

    try {
        app.parse(argc, argv);
    } catch (const CLI::CallForHelp& e) {
        app.exit(e);
        return false;
    } catch (const CLI::CallForAllHelp& e) {
        app.exit(e);
        return false;
    } catch (const CLI::ParseError& e) {
        std::string m = e.what();
        for (char& c : m)
            if (c == '\n') c = ' ';
        throw UsageError(m);
    }

    // Names of modes, colormaps and the camera are matched in any case.
    for (std::string* v : {&mode, &colormap, &camera})
        for (char& c : *v)
            c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));

    // Image and camera.
    if (width < 1 || height < 1 || width > 32768 || height > 32768)
        throw UsageError("--width and --height must be 1 to 32768 pixels, got " +
                         std::to_string(width) + "x" + std::to_string(height));
    if (static_cast<long long>(width) * height > (1ll << 28))
        throw UsageError("image of " + std::to_string(width) + "x" + std::to_string(height) +
                         " pixels is too large (at most 268 million pixels)");
    job.render.width = width;
    job.render.height = height;
    if (!parse_name(mode, job.render.mode))
        throw UsageError("--mode must be " + name_list<RenderMode>() + ", got '" + mode + "'");
    if (camera != "auto")
        throw UsageError("--camera accepts only 'auto' (or give --eye x,y,z), got '" + camera +
                         "'");
    if (!eye.empty()) {
        if (app.count("--camera") > 0)
            throw UsageError("--camera auto and --eye exclude each other");
        job.eye = vec3("--eye", eye);
    }
    if (!target.empty()) job.target = vec3("--target", target);
    if (!up.empty()) job.up = vec3("--up", up);
    if ((job.target || job.up) && !job.eye)
        throw UsageError("--target and --up need --eye (or use --camera auto)");
    if (job.eye && job.target && (*job.eye - *job.target).norm() == 0.0)
        throw UsageError("--eye and --target must differ");
    if (job.up && job.up->norm() == 0.0) throw UsageError("--up must not be zero");
    if (!(job.fov_deg > 0.0 && job.fov_deg < 180.0))
        throw UsageError("--fov must be between 0 and 180 degrees, got " +
                         CLI::detail::to_string(job.fov_deg));

    // Colour mapping.
    job.render.colour_map = !job.color_by.empty();
    if (app.count("--color-by") > 0 && job.color_by.empty())
        throw UsageError("--color-by needs an attribute name");
    if (!parse_name(colormap, job.render.colormap))
        throw UsageError("--colormap must be " + name_list<Colormap>() + ", got '" + colormap +
                         "'");
    if (!range.empty()) {
        const auto r = parse_list("--range", range, 2);
        if (!(r[0] < r[1])) throw UsageError("--range a,b needs a < b, got '" + range + "'");
        job.render.range_min = static_cast<float>(r[0]);
        job.render.range_max = static_cast<float>(r[1]);
        job.render.auto_range = false;
    }

    // Smoothing length.
    if (app.count("--h") > 0 && app.count("--particle-radius") > 0)
        throw UsageError("give either --h or --particle-radius, not both");
    if (app.count("--h") > 0) {
        positive("--h", h);
        job.constant_h = h;
    }
    if (app.count("--particle-radius") > 0) {
        positive("--particle-radius", radius);
        job.constant_h = 5.0 * radius;
    }

    // Outputs: never write over the input, never write two outputs to one file.
    if (job.out.empty() && job.depth_out.empty() && job.stats.empty()) {
        std::string stem = job.input.substr(job.input.find_last_of('/') + 1);
        const std::size_t dot = stem.find_last_of('.');
        if (dot != std::string::npos && dot > 0) stem = stem.substr(0, dot);
        job.out = stem + ".png";
    }
    if (!job.depth_out.empty()) {
        // Depth is float with +inf: an 8-bit format would clamp it.
        const std::size_t dot = job.depth_out.find_last_of('.');
        std::string ext = dot == std::string::npos ? "" : job.depth_out.substr(dot);
        for (char& c : ext)
            c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
        if (ext != ".exr" && ext != ".tif" && ext != ".tiff")
            throw UsageError("--depth-out needs a float image format (.exr, or .tif), got '" +
                             job.depth_out + "'");
    }
    for (const std::string* o : {&job.out, &job.depth_out, &job.stats})
        if (!o->empty() && *o == job.input)
            throw UsageError("output '" + *o + "' would overwrite the input");
    if ((!job.out.empty() && (job.out == job.depth_out || job.out == job.stats)) ||
        (!job.depth_out.empty() && job.depth_out == job.stats))
        throw UsageError("--out, --depth-out and --stats must name different files");

    // Threads and advanced knobs.
    if (job.threads < 0 || job.threads > 4096)
        throw UsageError("--threads must be 0 to 4096, got " + std::to_string(job.threads));
    job.preprocess.threads = job.threads;
    job.render.threads = job.threads;
    job.render.progress = !job.quiet;
    job.preprocess.attribute = job.color_by;
    positive("--iso", job.preprocess.iso);
    positive("--step", job.render.step);
    if (!(job.render.tolerance >= 0.0) || !std::isfinite(job.render.tolerance))
        throw UsageError("--tolerance must be a finite number >= 0 (0 = off)");
    if (job.render.bisection_iterations < 0 || job.render.bisection_iterations > 64)
        throw UsageError("--bisections must be 0 to 64");
    if (job.render.ao_samples < 0 || job.render.ao_samples > 4096)
        throw UsageError("--ao-samples must be 0 to 4096");
    if (!(job.render.absorption >= 0.0) || !std::isfinite(job.render.absorption))
        throw UsageError("--absorption must be >= 0");
    if (no_culling) job.render.offset_culling = 0.0;
    if (no_skipping) job.render.interval_skipping = false;
    if (no_fast_occlusion) job.render.occlusion_fast_path = false;
    return true;
}

} // namespace fluidray::cli
