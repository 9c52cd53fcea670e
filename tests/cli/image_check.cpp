// image_check — checks the images a test produced, independently of the program that wrote them:
// an RGBA PNG of the right size with fluid in it, a depth image without NaN, two PNGs alike, or
// a mock-solver output folder (one frame and one stats.jsonl line per visualised step).
#include "fluidray/io.hpp"

#include <nlohmann/json.hpp>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <set>
#include <string>
#include <vector>

namespace fs = std::filesystem;

namespace {

const char* const usage =
    "usage: image_check png FILE W H MIN_FLUID [MAX_FLUID]   fluid pixels in [MIN, MAX]\n"
    "       image_check png-covered FILE W H MIN [MAX]       pixels that are not background\n"
    "       image_check depth FILE W H MIN_HITS              no NaN, >= MIN_HITS finite\n"
    "       image_check diff A.png B.png MAX_CHANNEL MAX_PIXELS   A and B alike\n"
    "       image_check frames DIR W H MIN_FLUID STEP...     frames + stats.jsonl of a run\n"
    "A fluid pixel is one with colour (max - min channel > 16): the background is white and\n"
    "static triangles are grey, the default surface colour and the colour maps are not.\n"
    "A covered pixel is one more than 16/255 away from the white background in a channel.\n";

struct Failure {
    std::string what;
};

[[noreturn]] void fail(const std::string& what) { throw Failure{what}; }

long number(const char* text) {
    char* end = nullptr;
    const long v = std::strtol(text, &end, 10);
    if (end == text || *end != '\0' || v < 0) fail(std::string("not a count: '") + text + "'");
    return v;
}

std::size_t fluid_pixels(const fluidray::Image& img, bool covered) {
    std::size_t n = 0;
    for (std::size_t i = 0; i + 3 < img.rgba.size(); i += 4) {
        const auto [lo, hi] = std::minmax({img.rgba[i], img.rgba[i + 1], img.rgba[i + 2]});
        n += covered ? lo < 255 - 16 : hi - lo > 16;
    }
    return n;
}

void check_size(const std::string& path, const fluidray::Image& img, long w, long h) {
    if (img.width != w || img.height != h)
        fail(path + " is " + std::to_string(img.width) + "x" + std::to_string(img.height) +
             ", expected " + std::to_string(w) + "x" + std::to_string(h));
}

// An RGBA8 image of W x H with MIN..MAX fluid (or covered) pixels.
std::size_t check_png(const std::string& path, long w, long h, long min_fluid, long max_fluid,
                      bool covered = false) {
    std::error_code ec;
    if (!fs::is_regular_file(path, ec) || fs::file_size(path, ec) == 0)
        fail(path + " is missing or empty");
    const fluidray::Image img = fluidray::read_image(path);
    check_size(path, img, w, h);
    const std::size_t fluid = fluid_pixels(img, covered);
    std::printf("%s: %dx%d, %zu %s pixels\n", path.c_str(), img.width, img.height, fluid,
                covered ? "covered" : "fluid");
    if (fluid < static_cast<std::size_t>(min_fluid) ||
        (max_fluid >= 0 && fluid > static_cast<std::size_t>(max_fluid)))
        fail(path + " has " + std::to_string(fluid) + (covered ? " covered" : " fluid") +
             " pixels, expected " +
             std::to_string(min_fluid) + " to " +
             (max_fluid >= 0 ? std::to_string(max_fluid) : std::string("any")));
    return fluid;
}

void check_depth(const std::string& path, long w, long h, long min_hits) {
    const fluidray::Image img = fluidray::read_depth(path);
    check_size(path, img, w, h);
    std::size_t hits = 0, nan = 0, negative = 0;
    for (const float d : img.depth) {
        nan += std::isnan(d);
        hits += std::isfinite(d);
        negative += d < 0.0f;
    }
    std::printf("%s: %dx%d, %zu hits, %zu NaN, %zu negative\n", path.c_str(), img.width,
                img.height, hits, nan, negative);
    if (nan > 0 || negative > 0) fail(path + " has NaN or negative depths");
    if (hits < static_cast<std::size_t>(min_hits))
        fail(path + " has " + std::to_string(hits) + " hits, expected at least " +
             std::to_string(min_hits));
}

void check_diff(const std::string& a, const std::string& b, long max_channel, long max_pixels) {
    const fluidray::Image ia = fluidray::read_image(a), ib = fluidray::read_image(b);
    check_size(b, ib, ia.width, ia.height);
    int worst = 0;
    std::size_t pixels = 0;
    for (std::size_t i = 0; i < ia.rgba.size(); i += 4) {
        int d = 0;
        for (std::size_t c = 0; c < 4; ++c)
            d = std::max(d, std::abs(int(ia.rgba[i + c]) - int(ib.rgba[i + c])));
        worst = std::max(worst, d);
        pixels += d > 0;
    }
    std::printf("%s vs %s: max channel difference %d/255, %zu pixels differ\n", a.c_str(),
                b.c_str(), worst, pixels);
    if (worst > max_channel || pixels > static_cast<std::size_t>(max_pixels))
        fail("images differ by more than " + std::to_string(max_channel) + "/255 or in more than " +
             std::to_string(max_pixels) + " pixels");
}

// A mock-solver --out folder: exactly the frames of STEPS, each W x H with fluid, and a
// stats.jsonl with one line per visualised step naming that step, its frame and its size, with
// the timings SPEC "Mock solver" promises (render_s, solver_step_s) and no error.
void check_frames(const std::string& dir, long w, long h, long min_fluid,
                  const std::vector<long>& steps) {
    std::set<std::string> expected, found;
    for (const long s : steps) {
        char name[32];
        std::snprintf(name, sizeof name, "frame_%06ld.png", s);
        expected.insert(name);
        check_png((fs::path(dir) / name).string(), w, h, min_fluid, -1);
    }
    std::error_code ec;
    for (const auto& e : fs::directory_iterator(dir, ec))
        if (e.path().extension() == ".png") found.insert(e.path().filename().string());
    if (ec) fail(dir + ": " + ec.message());
    if (found != expected)
        fail(dir + " holds " + std::to_string(found.size()) + " PNG files, expected exactly " +
             std::to_string(expected.size()) + " frames");
    std::ifstream in(fs::path(dir) / "stats.jsonl");
    if (!in) fail(dir + "/stats.jsonl is missing");
    std::string line;
    std::size_t n = 0;
    while (std::getline(in, line)) {
        if (n >= steps.size())
            fail("stats.jsonl has more than " + std::to_string(steps.size()) + " lines");
        nlohmann::json j;
        try {
            j = nlohmann::json::parse(line);
        } catch (const std::exception& e) {
            fail("stats.jsonl line " + std::to_string(n + 1) + " is not JSON: " + e.what());
        }
        char name[32];
        std::snprintf(name, sizeof name, "frame_%06ld.png", steps[n]);
        const bool ok = j.is_object() && j.value("step", -1L) == steps[n] &&
                        j.value("image", std::string()) == name && j.value("width", -1L) == w &&
                        j.value("height", -1L) == h && !j.contains("error") &&
                        j.contains("render_s") && j.contains("solver_step_s");
        if (!ok)
            fail("stats.jsonl line " + std::to_string(n + 1) + " is not step " +
                 std::to_string(steps[n]) + ", image " + name + ", " + std::to_string(w) + "x" +
                 std::to_string(h) + " with render_s and solver_step_s and without error: " +
                 line.substr(0, 200));
        ++n;
    }
    if (n != steps.size())
        fail("stats.jsonl has " + std::to_string(n) + " lines, expected " +
             std::to_string(steps.size()));
    std::printf("%s: %zu frames and %zu stats lines as expected\n", dir.c_str(), expected.size(), n);
}

} // namespace

int main(int argc, char** argv) {
    try {
        const std::vector<std::string> a(argv + 1, argv + argc);
        if (a.size() >= 5 && a.size() <= 6 && (a[0] == "png" || a[0] == "png-covered")) {
            check_png(a[1], number(argv[3]), number(argv[4]), number(argv[5]),
                      a.size() == 6 ? number(argv[6]) : -1, a[0] == "png-covered");
        } else if (a.size() == 5 && a[0] == "depth") {
            check_depth(a[1], number(argv[3]), number(argv[4]), number(argv[5]));
        } else if (a.size() == 5 && a[0] == "diff") {
            check_diff(a[1], a[2], number(argv[4]), number(argv[5]));
        } else if (a.size() >= 6 && a[0] == "frames") {
            std::vector<long> steps;
            for (int i = 6; i < argc; ++i)
                steps.push_back(number(argv[i]));
            check_frames(a[1], number(argv[3]), number(argv[4]), number(argv[5]), steps);
        } else {
            std::fputs(usage, stderr);
            return 2;
        }
    } catch (const Failure& f) {
        std::fprintf(stderr, "image_check: FAIL: %s\n", f.what.c_str());
        return 1;
    } catch (const std::exception& e) {
        std::fprintf(stderr, "image_check: FAIL: %s\n", e.what());
        return 1;
    }
    return 0;
}
