// `fluidray-render compare`: depth error of one EXR against another (usually a --reference
// render), in units of h_avg, printed as JSON.
#include "fluidray/error.hpp"
#include "fluidray/io.hpp"
#include "options.hpp"
#include <CLI/CLI.hpp>
#include <cmath>
#include <fstream>
#include <iostream>
#include <nlohmann/json.hpp>

namespace fluidray::cli {

int compare_main(int argc, char** argv) {
    CLI::App app{"fluidray-render compare: depth error of image A against image B (e.g. the "
                 "--reference render): median/p99/max of |A - B| / h_avg over pixels both hit, and "
                 "the fraction of pixels where only one hits. Prints JSON.",
                 "fluidray-render compare"};
    std::string a, b, stats, out;
    double h_avg = 0.0;
    app.add_option("A.exr", a, "depth EXR (from --depth-out)")->required();
    app.add_option("B.exr", b, "depth EXR to compare with (the reference)")->required();
    app.add_option("--h-avg", h_avg,
                   "mean smoothing length (world units) the errors are divided by");
    app.add_option("--stats", stats, "take h_avg from this stats.json of a render instead");
    app.add_option("--out", out, "also write the JSON to this file");
    bool quiet = false;
    app.add_flag("--quiet", quiet,
                 "accepted for symmetry with rendering; compare prints no progress");
    try {
        app.parse(argc, argv);
    } catch (const CLI::CallForHelp& e) {
        return app.exit(e);
    } catch (const CLI::ParseError& e) {
        std::string m = e.what();
        for (char& c : m)
            if (c == '\n') c = ' ';
        throw UsageError(m);
    }
    if (app.count("--h-avg") > 0 && !stats.empty())
        throw UsageError("give either --h-avg or --stats, not both");
    if (!stats.empty()) {
        std::ifstream in(stats);
        if (!in) throw RunError(stats + ": cannot open");
        nlohmann::json j;
        try {
            in >> j;
            h_avg = j.at("h_avg").get<double>();
        } catch (const std::exception&) {
            throw RunError(stats + ": not a stats.json with an 'h_avg' number");
        }
        if (!(h_avg > 0.0) || !std::isfinite(h_avg))
            throw RunError(stats + ": h_avg must be a positive number");
    } else if (app.count("--h-avg") == 0) {
        throw UsageError("give --h-avg X or --stats stats.json (errors are in units of h_avg)");
    } else if (!(h_avg > 0.0) || !std::isfinite(h_avg)) {
        throw UsageError("--h-avg must be a positive number");
    }
    const Image da = read_depth(a), db = read_depth(b);
    if (da.width != db.width || da.height != db.height)
        throw RunError("images differ in size: " + a + " is " + std::to_string(da.width) + "x" +
                       std::to_string(da.height) + ", " + b + " is " + std::to_string(db.width) +
                       "x" + std::to_string(db.height));
    const DepthError e = compare_depth(da, db, h_avg);
    nlohmann::ordered_json j = {
        {"median", e.median},
        {"p99", e.p99},
        {"max", e.max},
        {"mismatch_fraction", e.mismatch_fraction},
        {"both_hit", e.both_hit},
        {"pixels", static_cast<std::size_t>(da.width) * static_cast<std::size_t>(da.height)},
        {"h_avg", h_avg}};
    const std::string text = j.dump(2) + "\n";
    if (!out.empty()) write_text(out, text);
    std::cout << text;
    return 0;
}

} // namespace fluidray::cli
