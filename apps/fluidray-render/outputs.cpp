// PendingOutputs: stage under a temporary name, rename all at the end, remove on failure.
#include "outputs.hpp"
#include "options.hpp"
#include <cerrno>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <system_error>
#include <unistd.h>

namespace fluidray::cli {

namespace fs = std::filesystem;

PendingOutputs::~PendingOutputs() {
    std::error_code ec;
    for (const Entry& e : entries_)
        fs::remove(e.temp, ec);
}

std::string PendingOutputs::stage(const std::string& path) {
    const fs::path p(path);
    const fs::path dir = p.has_parent_path() ? p.parent_path() : fs::path(".");
    const std::string temp =
        (dir / ("." + p.filename().string() + ".part" + std::to_string(::getpid()) +
                p.extension().string()))
            .string();
    std::FILE* f = std::fopen(temp.c_str(), "wbx");
    if (f == nullptr)
        throw RunError(path + ": cannot create a file in folder '" + dir.string() + "' (" +
                       std::strerror(errno) + ")");
    std::fclose(f);
    entries_.push_back({temp, path});
    return temp;
}

void PendingOutputs::commit() {
    std::error_code ec;
    for (std::size_t i = 0; i < entries_.size(); ++i) {
        fs::rename(entries_[i].temp, entries_[i].final_path, ec);
        if (!ec) continue;
        const std::string failed = entries_[i].final_path + ": cannot write (" + ec.message() + ")";
        // The earlier outputs are already in place: take them away again, so that the run
        // leaves none; the destructor removes the temporary files still staged.
        for (std::size_t j = 0; j < i; ++j)
            fs::remove(entries_[j].final_path, ec);
        entries_.erase(entries_.begin(), entries_.begin() + static_cast<std::ptrdiff_t>(i));
        throw RunError(failed);
    }
    entries_.clear();
}

} // namespace fluidray::cli
