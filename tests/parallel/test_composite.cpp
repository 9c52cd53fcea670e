// Sort-last compositing under mpirun (lib/parallel/composite.*): every rank makes its own seeded
// random fragments, and the image composited over the ranks must equal the per-pixel reduction
// of all ranks' fragments done serially (each rank can regenerate every rank's fragments):
// nearest depth exactly (ties included), "over" within float rounding. Sizes that do not divide
// by the rank count and fewer rows than ranks are included.
#include "mpi_check.hpp"
#include "parallel/communicator.hpp"
#include "parallel/composite.hpp"
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <limits>
#include <random>
#include <string>
#include <vector>

using namespace fluidray;
using detail::Fragment;

namespace {

using testing::expect;

constexpr float kInf = std::numeric_limits<float>::infinity();

uint32_t word(const Image& im, std::size_t i) {
    uint32_t w = 0;
    std::memcpy(&w, &im.rgba[4 * i], 4);
    return w;
}

// Rank r's opaque image: a third of the pixels missed (+inf, the shared background colour), the
// rest at a depth from a small set, so that equal depths on several ranks occur.
Image opaque_image(int w, int h, int rank, unsigned seed) {
    std::mt19937 rng(seed * 7919u + static_cast<unsigned>(rank));
    std::uniform_int_distribution<int> level(0, 11), byte(0, 255);
    Image im;
    im.width = w;
    im.height = h;
    im.rgba.resize(4 * static_cast<std::size_t>(w) * h);
    im.depth.resize(static_cast<std::size_t>(w) * h);
    for (std::size_t i = 0; i < im.depth.size(); ++i) {
        const int l = level(rng);
        im.depth[i] = l < 4 ? kInf : 0.25f * static_cast<float>(l);
        for (int c = 0; c < 4; ++c)
            im.rgba[4 * i + c] = l < 4 ? static_cast<uint8_t>(10 + c) : static_cast<uint8_t>(byte(rng));
    }
    return im;
}

// Rank r's transparent fragments: empty (+inf, 0, 1) for a quarter of the pixels.
std::vector<Fragment> fragments(int w, int h, int rank, unsigned seed) {
    std::mt19937 rng(seed * 104729u + static_cast<unsigned>(rank));
    std::uniform_real_distribution<float> u(0.0f, 1.0f);
    std::vector<Fragment> f(static_cast<std::size_t>(w) * h);
    for (Fragment& x : f) {
        if (u(rng) < 0.25f) {
            x = {kInf, {0, 0, 0}, 1.0f};
            continue;
        }
        const float t = u(rng);
        x = {1.0f + 10.0f * u(rng), {u(rng) * (1 - t), u(rng) * (1 - t), u(rng) * (1 - t)}, t};
    }
    return f;
}

void check_nearest(int w, int h, unsigned seed, const Communicator& comm) {
    const std::string tag = std::to_string(w) + "x" + std::to_string(h) + " seed " +
                            std::to_string(seed) + " at " + std::to_string(comm.size) + " ranks";
    detail::CompositeStats stats;
    const Image got = detail::composite_nearest(opaque_image(w, h, comm.rank, seed), comm, 0, &stats);
    const std::size_t n = static_cast<std::size_t>(w) * h;
    // No rank sends more than one packed image (8 bytes a pixel) in the reduce-scatter.
    expect(stats.reduce_bytes <= 8 * n, "nearest: reduce-scatter bytes within one image, " + tag);
    if (comm.rank != 0) {
        expect(got.rgba.empty(), "nearest: empty image off the root, " + tag);
        return;
    }
    std::vector<Image> all;
    for (int r = 0; r < comm.size; ++r) all.push_back(opaque_image(w, h, r, seed));
    std::size_t wrong = 0;
    for (std::size_t i = 0; i < n; ++i) {
        int best = 0;
        for (int r = 1; r < comm.size; ++r) {
            const Image& a = all[static_cast<std::size_t>(r)];
            const Image& b = all[static_cast<std::size_t>(best)];
            // A tie at equal depth goes to the smaller RGBA read as one 32-bit word.
            const bool nearer = a.depth[i] < b.depth[i] ||
                                (a.depth[i] == b.depth[i] && word(a, i) < word(b, i));
            if (nearer) best = r;
        }
        const Image& b = all[static_cast<std::size_t>(best)];
        bool same = got.depth[i] == b.depth[i] || (std::isinf(got.depth[i]) && std::isinf(b.depth[i]));
        for (int c = 0; c < 4; ++c) same = same && got.rgba[4 * i + c] == b.rgba[4 * i + c];
        wrong += same ? 0 : 1;
    }
    expect(got.width == w && got.height == h, "nearest: size, " + tag);
    expect(wrong == 0, "nearest: " + std::to_string(wrong) + " pixels differ from the serial "
                       "reduction, " + tag);
}

void check_over(int w, int h, unsigned seed, const Communicator& comm) {
    const std::string tag = std::to_string(w) + "x" + std::to_string(h) + " seed " +
                            std::to_string(seed) + " at " + std::to_string(comm.size) + " ranks";
    detail::CompositeStats stats;
    const std::vector<Fragment> got =
        detail::composite_over(fragments(w, h, comm.rank, seed), w, h, comm, 0, &stats);
    // A rank sends at most its contributing fragments, 24 bytes each: one image's worth.
    expect(stats.reduce_bytes <= 24 * static_cast<std::size_t>(w) * h,
           "over: all-to-all bytes within one image, " + tag);
    if (comm.rank != 0) return;
    std::vector<std::vector<Fragment>> all;
    for (int r = 0; r < comm.size; ++r) all.push_back(fragments(w, h, r, seed));
    // The serial reference: every rank's contributing fragments of the pixel, blended front to
    // back. The composite sorts and blends the same fragments the same way, so it is exact.
    std::size_t wrong = 0;
    for (std::size_t i = 0; i < got.size(); ++i) {
        std::vector<Fragment> px;
        for (const auto& a : all)
            if (!std::isinf(a[i].depth)) px.push_back(a[i]);
        const Fragment want = detail::blend_front_to_back(px);
        bool same = (got[i].depth == want.depth || (std::isinf(got[i].depth) && std::isinf(want.depth))) &&
                    got[i].transmittance == want.transmittance;
        for (int c = 0; c < 3; ++c) same = same && got[i].colour[c] == want.colour[c];
        wrong += same ? 0 : 1;
    }
    expect(wrong == 0, "over: " + std::to_string(wrong) + " pixels differ from the serial "
                       "front-to-back blend, " + tag);
}

} // namespace

int main(int argc, char** argv) {
    MPI_Init(&argc, &argv);
    {
        Communicator comm = Communicator::from_fortran(MPI_Comm_c2f(MPI_COMM_WORLD));
        const int sizes[][2] = {{64, 48}, {37, 23}, {5, 2}};
        for (const auto& s : sizes)
            for (unsigned seed = 1; seed <= 3; ++seed) {
                check_nearest(s[0], s[1], seed, comm);
                check_over(s[0], s[1], seed, comm);
            }
        // The tiles cover the rows once, in order.
        for (int h : {1, 2, 7, 540})
            for (int k = 1; k <= 9; ++k) {
                int next = 0;
                for (int r = 0; r < k; ++r) {
                    const detail::RowTile t = detail::row_tile(h, k, r);
                    expect(t.first == next && t.count >= h / k && t.count <= h / k + 1,
                           "row_tile " + std::to_string(h) + " rows, " + std::to_string(k) + " ranks");
                    next += t.count;
                }
                expect(next == h, "row_tile covers every row");
            }
    }
    return testing::finish();
}
