// render/image.cpp — comparison of depth images (error against the reference renderer).
#include "fluidray/error.hpp"
#include "fluidray/render.hpp"
#include <algorithm>
#include <cmath>

namespace fluidray {

DepthError compare_depth(const Image& a, const Image& b, double h_avg) {
    if (a.width != b.width || a.height != b.height || a.depth.size() != b.depth.size())
        throw Error(Stage::Render, "compare_depth: image sizes differ (" + std::to_string(a.width) +
                                       "x" + std::to_string(a.height) + " vs " +
                                       std::to_string(b.width) + "x" + std::to_string(b.height) +
                                       ")");
    if (!(h_avg > 0.0)) throw Error(Stage::Render, "compare_depth: h_avg must be > 0");
    DepthError e;
    std::vector<double> err;
    err.reserve(a.depth.size());
    std::size_t mismatch = 0;
    for (std::size_t i = 0; i < a.depth.size(); ++i) {
        const bool ha = std::isfinite(a.depth[i]), hb = std::isfinite(b.depth[i]);
        if (ha && hb)
            err.push_back(std::abs(double(a.depth[i]) - double(b.depth[i])) / h_avg);
        else if (ha != hb)
            ++mismatch;
    }
    e.both_hit = err.size();
    e.mismatch_fraction = a.depth.empty() ? 0.0 : double(mismatch) / double(a.depth.size());
    if (err.empty()) return e;
    auto quantile = [&](double q) {
        const std::size_t k =
            std::min(err.size() - 1, std::size_t(q * double(err.size() - 1) + 0.5));
        std::nth_element(err.begin(), err.begin() + std::ptrdiff_t(k), err.end());
        return err[k];
    };
    e.median = quantile(0.5);
    e.p99 = quantile(0.99);
    e.max = *std::max_element(err.begin(), err.end());
    return e;
}

} // namespace fluidray
