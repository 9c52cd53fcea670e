// Output commit of fluidray-render: outputs are written under hidden temporary names next to
// their final names and renamed together at the end, so a run that fails leaves no output.
#pragma once
#include <string>
#include <vector>

namespace fluidray::cli {

class PendingOutputs {
  public:
    PendingOutputs() = default;
    PendingOutputs(const PendingOutputs&) = delete;
    PendingOutputs& operator=(const PendingOutputs&) = delete;
    // Removes every staged file that was not committed (the run failed).
    ~PendingOutputs();

    // Creates an empty file under a hidden temporary name in the folder of `path`, ending in
    // its extension (which picks the image writer), and returns that name; the caller writes
    // the output there later. Staging before the work starts shows early that the folder
    // takes a new file. Throws RunError naming `path` when it does not.
    std::string stage(const std::string& path);
    // Renames every staged file to its final name. If one rename fails, the outputs already
    // renamed are removed again and RunError names the path that failed.
    void commit();

  private:
    struct Entry {
        std::string temp, final_path;
    };
    std::vector<Entry> entries_;
};

} // namespace fluidray::cli
