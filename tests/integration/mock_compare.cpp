// mock_compare.cpp — compares two mock-solver output folders: the same frames, each pixel within a
// tolerance, images not blank, and identical state checksums (checksums.txt, which both must have).
#include "fluidray/io.hpp"

#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <set>
#include <string>

namespace fs = std::filesystem;

namespace {

std::set<std::string> frames_in(const fs::path& dir) {
    std::set<std::string> out;
    std::error_code ec;
    for (const auto& e : fs::directory_iterator(dir, ec)) {
        const std::string name = e.path().filename().string();
        if (name.rfind("frame_", 0) == 0 && e.path().extension() == ".png") out.insert(name);
    }
    return out;
}

std::string slurp(const fs::path& p) {
    std::ifstream f(p);
    return std::string(std::istreambuf_iterator<char>(f), std::istreambuf_iterator<char>());
}

} // namespace

int main(int argc, char** argv) {
    if (argc < 3) {
        std::fprintf(stderr, "usage: mock_compare DIR_A DIR_B [TOLERANCE (0..255, default 1)] "
                             "[MIN_FRAMES (default 1)]\n");
        return 2;
    }
    const fs::path a = argv[1], b = argv[2];
    const int tolerance = argc > 3 ? std::atoi(argv[3]) : 1;
    const std::size_t min_frames = argc > 4 ? static_cast<std::size_t>(std::atoi(argv[4])) : 1;
    const std::set<std::string> fa = frames_in(a), fb = frames_in(b);
    if (fa != fb) {
        std::fprintf(stderr, "mock_compare: %s has %zu frames, %s has %zu; the sets differ\n",
                     a.c_str(), fa.size(), b.c_str(), fb.size());
        return 1;
    }
    if (fa.size() < min_frames) {
        std::fprintf(stderr, "mock_compare: %zu frames, expected at least %zu\n", fa.size(),
                     min_frames);
        return 1;
    }
    int failures = 0;
    for (const std::string& name : fa) {
        try {
            const fluidray::Image ia = fluidray::read_image((a / name).string());
            const fluidray::Image ib = fluidray::read_image((b / name).string());
            if (ia.width != ib.width || ia.height != ib.height ||
                ia.rgba.size() != ib.rgba.size()) {
                std::fprintf(stderr, "mock_compare: %s: sizes differ (%dx%d vs %dx%d)\n",
                             name.c_str(), ia.width, ia.height, ib.width, ib.height);
                ++failures;
                continue;
            }
            int worst = 0;
            std::size_t differing = 0, foreground = 0;
            for (std::size_t i = 0; i < ia.rgba.size(); ++i) {
                const int d = std::abs(static_cast<int>(ia.rgba[i]) - static_cast<int>(ib.rgba[i]));
                worst = std::max(worst, d);
                differing += d > 0;
                foreground += ia.rgba[i] != ia.rgba[i % 4]; // differs from the top-left pixel
            }
            std::printf(
                "%s: max channel difference %d/255, %zu channels differ, %zu foreground channels\n",
                name.c_str(), worst, differing, foreground);
            if (worst > tolerance) {
                std::fprintf(stderr, "mock_compare: %s: difference %d exceeds tolerance %d\n",
                             name.c_str(), worst, tolerance);
                ++failures;
            }
            if (foreground == 0) {
                std::fprintf(stderr, "mock_compare: %s is blank\n", name.c_str());
                ++failures;
            }
        } catch (const std::exception& e) {
            std::fprintf(stderr, "mock_compare: %s: %s\n", name.c_str(), e.what());
            ++failures;
        }
    }
    // The solver state checksums always: a run without them (no --checksum, or it never got
    // that far) cannot show that fluidray left the state alone, so a missing file fails.
    const fs::path ca = a / "checksums.txt", cb = b / "checksums.txt";
    for (const fs::path& c : {ca, cb})
        if (!fs::exists(c)) {
            std::fprintf(stderr, "mock_compare: %s is missing (run the solver with --checksum)\n",
                         c.c_str());
            ++failures;
        }
    if (fs::exists(ca) && fs::exists(cb)) {
        const std::string sa = slurp(ca), sb = slurp(cb);
        if (sa.empty() || sa != sb) {
            std::fprintf(stderr, "mock_compare: solver state checksums differ:\n%s---\n%s",
                         sa.c_str(), sb.c_str());
            ++failures;
        } else {
            std::printf("solver state checksums identical:\n%s", sa.c_str());
        }
    }
    return failures == 0 ? 0 : 1;
}
