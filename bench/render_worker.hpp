// render_worker.hpp — shared by the render benchmarks that time in worker processes
// (bench_render_floor, bench_render_targets): the two scenes' inputs and views, the worker
// process reached through pipes and its loop (one JSON line per command), raw images passed
// through files, and the JSON of errors and repeated timings.
#pragma once
#include "render_common.hpp"
#include "fluidray/io.hpp"
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <map>
#include <sstream>
#include <stdexcept>
#include <string>
#include <sys/wait.h>
#include <utility>
#include <vector>

namespace bench {

// The particles of a benchmark scene and how they are preprocessed: the shared SPlisHSPlasH
// frame ("splishsplash", constant h) or the generated dam break ("dam_break", seed 1, carrying
// "speed" for colour mapping).
struct SceneInput {
    fluidray::ParticleData data;
    double constant_h = 0.0;
    fluidray::PreprocessConfig config;
    fluidray::ParticleFrame frame() const { return data.frame(constant_h); }
};

inline SceneInput scene_input(const std::string& name, std::size_t dam_break_particles) {
    SceneInput in;
    if (name == "splishsplash") {
        const std::string path =
            (std::filesystem::path(__FILE__).parent_path() / ".." / ".." / "shared" / "data" /
             "dambreak_splishsplash_t2.00.vtk")
                .lexically_normal()
                .string();
        in.data = fluidray::read_particles(path);
        in.constant_h = 5 * 0.008; // --particle-radius 0.008 (README of the shared data)
    } else if (name == "dam_break") {
        in.data = fluidray::generate_dam_break(dam_break_particles, 1);
        in.config.attribute = "speed";
    } else {
        throw std::runtime_error("unknown scene '" + name + "'");
    }
    return in;
}

// Eye at this fraction of the auto camera's distance for the close view, per scene, so that
// 40-50 % of the pixels show fluid (coverage is measured and stored).
inline std::map<std::string, double> default_close_zoom() {
    return {{"splishsplash", 0.4}, {"dam_break", 0.2}};
}

// zoom 1: the auto camera. zoom < 1: its direction, aimed at the fluid's centre of mass (the
// bounds' centre can be mid-air over the spray) with the eye at `zoom` of its distance.
inline fluidray::Camera view_camera(const fluidray::SurfaceModel& m, double zoom, int w, int h) {
    fluidray::Camera cam = auto_camera(m, double(w) / h);
    if (zoom == 1.0) return cam;
    Eigen::Vector3d sum = Eigen::Vector3d::Zero();
    for (const auto& c : m.centre)
        sum += c.cast<double>();
    for (const auto& c : m.inner_centre)
        sum += c.cast<double>();
    const double n = double(m.thick_count() + m.inner_count());
    const Eigen::Vector3d target = m.origin + sum / std::max(n, 1.0);
    cam.eye = target + zoom * (cam.eye - cam.target);
    cam.target = target;
    return cam;
}

// Depth (float) to `path`, RGBA8 to `path`.rgba.
inline void write_raw(const std::string& path, const fluidray::Image& img) {
    std::ofstream f(path, std::ios::binary);
    f.write(reinterpret_cast<const char*>(img.depth.data()),
            std::streamsize(img.depth.size() * sizeof(float)));
    std::ofstream c(path + ".rgba", std::ios::binary);
    c.write(reinterpret_cast<const char*>(img.rgba.data()), std::streamsize(img.rgba.size()));
}

// What write_raw wrote; colours only when there are (an older baseline writes depth only).
inline fluidray::Image read_raw(const std::string& path, int W, int H) {
    fluidray::Image img;
    img.width = W;
    img.height = H;
    img.depth.resize(std::size_t(W) * H);
    std::ifstream f(path, std::ios::binary), c(path + ".rgba", std::ios::binary);
    f.read(reinterpret_cast<char*>(img.depth.data()),
           std::streamsize(img.depth.size() * sizeof(float)));
    if (!f) throw std::runtime_error("cannot read " + path);
    if (c) {
        img.rgba.resize(4 * img.depth.size());
        c.read(reinterpret_cast<char*>(img.rgba.data()), std::streamsize(img.rgba.size()));
    }
    return img;
}

// A worker process (`exe --worker`) reached through two pipes: one command line in, one JSON
// line out.
class Worker {
  public:
    explicit Worker(const std::string& exe) {
        int to[2], from[2];
        if (pipe(to) != 0 || pipe(from) != 0) throw std::runtime_error("pipe failed");
        pid_ = fork();
        if (pid_ < 0) throw std::runtime_error("fork failed");
        if (pid_ == 0) {
            dup2(to[0], 0);
            dup2(from[1], 1);
            close(to[1]);
            close(from[0]);
            execl(exe.c_str(), exe.c_str(), "--worker", static_cast<char*>(nullptr));
            std::perror(exe.c_str());
            _exit(127);
        }
        close(to[0]);
        close(from[1]);
        in_ = fdopen(to[1], "w");
        out_ = fdopen(from[0], "r");
    }
    ~Worker() {
        std::fclose(in_); // end of input: the worker's loop ends
        std::fclose(out_);
        int status = 0;
        waitpid(pid_, &status, 0);
    }
    Worker(const Worker&) = delete;
    Worker& operator=(const Worker&) = delete;

    nlohmann::json ask(const std::string& command) {
        std::fprintf(in_, "%s\n", command.c_str());
        std::fflush(in_);
        std::string line;
        for (int c; (c = std::fgetc(out_)) != EOF && c != '\n';)
            line += char(c);
        if (line.empty()) throw std::runtime_error("worker died on '" + command + "'");
        nlohmann::json j = nlohmann::json::parse(line);
        if (j.contains("error"))
            throw std::runtime_error("'" + command + "': " + j["error"].get<std::string>());
        return j;
    }

  private:
    pid_t pid_ = -1;
    FILE* in_ = nullptr;
    FILE* out_ = nullptr;
};

// A worker's loop: a command line `cmd name ...` in, one JSON line out. handle(cmd, name, rest)
// returns the reply, null for an unknown command; an exception becomes {"error": ...}.
template <class F> int serve(F&& handle) {
    for (std::string line; std::getline(std::cin, line);) {
        std::istringstream in(line);
        std::string cmd, name;
        in >> cmd >> name;
        nlohmann::json r;
        try {
            r = handle(cmd, name, in);
            if (r.is_null()) r = {{"error", "unknown command '" + cmd + "'"}};
        } catch (const std::exception& e) {
            r = {{"error", e.what()}};
        }
        std::cout << r.dump() << std::endl;
    }
    return 0;
}

// The path of the running program (to start itself as a worker).
inline std::string self_exe() { return std::filesystem::read_symlink("/proc/self/exe").string(); }

// Colour of `a` against `b`: mean |difference| per channel (of 255) and the share of pixels
// with a channel more than 8/255 off.
inline nlohmann::json colour_json(const fluidray::Image& a, const fluidray::Image& b) {
    double sum = 0;
    std::size_t off = 0;
    for (std::size_t i = 0; i < a.depth.size(); ++i) {
        int worst = 0;
        for (int k = 0; k < 3; ++k) {
            const int d = std::abs(int(a.rgba[4 * i + k]) - int(b.rgba[4 * i + k]));
            sum += d;
            worst = std::max(worst, d);
        }
        off += worst > 8 ? 1 : 0;
    }
    const double n = double(a.depth.size());
    return {{"mean_abs", sum / (3 * n)}, {"off_8_fraction", double(off) / n}};
}

inline nlohmann::json error_json(const fluidray::DepthError& e) {
    return {{"median", e.median},
            {"p99", e.p99},
            {"max", e.max},
            {"mismatch_fraction", e.mismatch_fraction},
            {"both_hit", e.both_hit}};
}

// Fastest wall and CPU of the replies, and all of them.
inline nlohmann::json best_of(const std::vector<nlohmann::json>& rs) {
    double w = 1e300, c = 1e300;
    nlohmann::json walls = nlohmann::json::array(), cpus = nlohmann::json::array();
    for (const auto& r : rs) {
        w = std::min(w, r["wall_s"].get<double>());
        c = std::min(c, r["cpu_s"].get<double>());
        walls.push_back(r["wall_s"]);
        cpus.push_back(r["cpu_s"]);
    }
    nlohmann::json j = rs.back();
    j["wall_s"] = w;
    j["cpu_s"] = c;
    j["runs_wall_s"] = walls;
    j["runs_cpu_s"] = cpus;
    return j;
}

inline std::pair<int, int> parse_size(const std::string& s) {
    int w = 0, h = 0;
    if (std::sscanf(s.c_str(), "%dx%d", &w, &h) != 2 || w <= 0 || h <= 0)
        throw std::runtime_error("size '" + s + "' is not WxH");
    return {w, h};
}

// A folder for the raw images passed between the workers and the driver, removed at the end.
class TempDir {
  public:
    explicit TempDir(const std::string& name)
        : path_((std::filesystem::temp_directory_path() /
                 (name + "." + std::to_string(getpid())))
                    .string()) {
        std::filesystem::create_directories(path_);
    }
    ~TempDir() {
        std::error_code ec;
        std::filesystem::remove_all(path_, ec);
    }
    TempDir(const TempDir&) = delete;
    TempDir& operator=(const TempDir&) = delete;
    const std::string& path() const { return path_; }

  private:
    std::string path_;
};

} // namespace bench
