// io_read.cpp — read time of a particle file (default: the shared SPlisHSPlasH dam-break frame,
// legacy binary VTK): the timing that the unit tests leave to the benchmarks.
#include "bench_common.hpp"
#include "fluidray/io.hpp"
#include <CLI/CLI.hpp>

namespace {
int run(int argc, char** argv) {
    bench::Session session;
    CLI::App app{"bench_io_read: read_particles() time of one file"};
    std::string input = (std::filesystem::path(__FILE__).parent_path() / ".." / ".." / "shared" /
                         "data" / "dambreak_splishsplash_t2.00.vtk")
                            .lexically_normal()
                            .string();
    int repeat = 5;
    std::string out = bench::results_path("io_read.json");
    app.add_option("--input", input, "particle file (.vtk, .ply, .csv)");
    app.add_option("--repeat", repeat, "timed reads after a warm-up (fastest kept)")
        ->check(CLI::Range(1, 1000));
    app.add_option("--out", out, "JSON output file ('' = none)");
    CLI11_PARSE(app, argc, argv);

    std::error_code ec;
    const auto bytes = std::filesystem::file_size(input, ec);
    if (ec) {
        std::cerr << "bench_io_read: cannot read " << input << ": " << ec.message() << "\n";
        return 1;
    }
    std::size_t particles = 0;
    std::function<bench::Sample()> read = [&] {
        return bench::timed([&] { particles = fluidray::read_particles(input).count(); });
    };
    read(); // warm-up: the file into the page cache
    const bench::Series t = bench::interleaved(repeat, {read})[0];
    nlohmann::json j;
    j["benchmark"] = "io_read";
    j["input"] = std::filesystem::path(input).filename().string();
    j["bytes"] = bytes;
    j["particles"] = particles;
    j["repeat"] = repeat;
    j["read_s"] = t.best_wall();
    j["read_cpu_s"] = t.best_cpu();
    j["mb_per_s"] = bench::ratio(double(bytes) / 1e6, t.best_wall());
    j["runs"] = t.runs_json();
    j["note"] = "warm page cache (one untimed read first); fastest of `repeat` reads";
    j["machine"] = session.machine();
    return bench::emit(j, out) ? 0 : 1;
}
} // namespace

int main(int argc, char** argv) {
    return bench::guarded("bench_io_read", [&] { return run(argc, argv); });
}
