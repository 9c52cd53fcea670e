// PendingOutputs of fluidray-render: staged files appear under their final names only at
// commit(); a failed run, or a commit whose rename fails halfway, leaves no output at all.
#define CATCH_CONFIG_MAIN
#include "options.hpp"
#include "outputs.hpp"
#include <catch2/catch.hpp>
#include <filesystem>
#include <fstream>

namespace fs = std::filesystem;
using fluidray::cli::PendingOutputs;
using fluidray::cli::RunError;

namespace {

// A fresh, empty folder under the build tree for one test case.
fs::path fresh(const std::string& name) {
    const fs::path d = fs::current_path() / "test_outputs" / name;
    fs::remove_all(d);
    fs::create_directories(d);
    return d;
}

void put(const std::string& path, const std::string& text) { std::ofstream(path) << text; }

std::size_t entries(const fs::path& d) {
    return static_cast<std::size_t>(std::distance(fs::directory_iterator(d), {}));
}

} // namespace

TEST_CASE("staged outputs are hidden until commit, then renamed", "[cli][outputs]") {
    const fs::path d = fresh("commit");
    {
        PendingOutputs out;
        const std::string a = out.stage((d / "a.png").string());
        const std::string b = out.stage((d / "b.json").string());
        CHECK(fs::path(a).filename().string().front() == '.');
        CHECK(fs::path(a).extension() == ".png"); // the extension picks the image writer
        CHECK(fs::path(b).extension() == ".json");
        put(a, "image");
        put(b, "stats");
        CHECK_FALSE(fs::exists(d / "a.png"));
        out.commit();
    }
    CHECK(fs::exists(d / "a.png"));
    CHECK(fs::exists(d / "b.json"));
    CHECK(entries(d) == 2); // no temporary file left
}

TEST_CASE("a run that fails before commit leaves nothing", "[cli][outputs]") {
    const fs::path d = fresh("abandon");
    {
        PendingOutputs out;
        put(out.stage((d / "a.png").string()), "image");
        out.stage((d / "b.exr").string());
        CHECK(entries(d) == 2);
    }
    CHECK(entries(d) == 0);
}

TEST_CASE("a rename failing at commit removes the outputs already renamed", "[cli][outputs]") {
    const fs::path d = fresh("rollback");
    PendingOutputs out;
    put(out.stage((d / "a.png").string()), "image");
    put(out.stage((d / "b.json").string()), "stats");
    // b.json becomes a non-empty folder after the checks: the second rename must fail.
    fs::create_directories(d / "b.json" / "x");
    try {
        out.commit();
        FAIL("commit succeeded");
    } catch (const RunError& e) {
        CHECK(std::string(e.what()).find("b.json: cannot write") != std::string::npos);
    }
    CHECK_FALSE(fs::exists(d / "a.png"));
    fs::remove_all(d / "b.json");
    CHECK(entries(d) == 1); // the staged b.json until `out` goes
}

TEST_CASE("a folder that takes no new file fails when staging", "[cli][outputs]") {
    PendingOutputs out;
    try {
        out.stage("/proc/stats.json");
        FAIL("staged a file in /proc");
    } catch (const RunError& e) {
        CHECK(std::string(e.what()).find("/proc/stats.json: cannot create a file in folder "
                                         "'/proc'") != std::string::npos);
    }
}
