// Rank 0's files of a frame: the PNG under a temporary name renamed into place, then the line.
#include "insitu/publish.hpp"
#include "fluidray/error.hpp"
#include "fluidray/io.hpp"
#include <cstdio>
#include <filesystem>
#include <system_error>

namespace fluidray {

void append_line(const std::string& path, const std::string& line) {
    std::FILE* f = std::fopen(path.c_str(), "ab");
    if (f == nullptr) throw Error(Stage::IO, "cannot open '" + path + "' for appending");
    const std::string text = line + "\n";
    const bool ok = std::fwrite(text.data(), 1, text.size(), f) == text.size();
    const bool closed = std::fclose(f) == 0;
    if (!ok || !closed) throw Error(Stage::IO, "writing to '" + path + "' failed");
}

std::string write_frame_files(const EngineSettings& s, const Image& image, FrameStats& stats) {
    if (!s.writes_images() && !s.writes_stats()) return "";
    namespace fs = std::filesystem;
    const fs::path dir(s.out_dir);
    std::error_code ec;
    fs::create_directories(dir, ec);
    if (ec) throw Error(Stage::IO, "cannot create out_dir '" + dir.string() + "': " + ec.message());
    if (s.writes_images()) {
        char name[64];
        std::snprintf(name, sizeof name, "frame_%06lld.png",
                      static_cast<long long>(stats.in_situ->step));
        // Written under a temporary name first, so a failed write never leaves half a frame.
        const fs::path final_path = dir / name;
        const fs::path tmp_path = dir / (std::string(".") + name + ".part.png");
        write_image(tmp_path.string(), image);
        fs::rename(tmp_path, final_path, ec);
        if (ec) {
            fs::remove(tmp_path, ec);
            throw Error(Stage::IO, "cannot rename the frame to '" + final_path.string() + "'");
        }
        stats.in_situ->image = name;
    }
    if (s.writes_stats()) append_line((dir / "stats.jsonl").string(), stats_json(stats));
    return stats.in_situ->image;
}

} // namespace fluidray
