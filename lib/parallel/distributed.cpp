// Gathers of owned particles (to every rank or to rank 0), preprocessing at rank 0 with the
// model broadcast, and the sort-first row-band render with an MPI_Gatherv of pixels.
#include "distributed.hpp"
#include "core/timing.hpp"
#include "fluidray/error.hpp"
#include "halo.hpp"
#include "mpi_util.hpp"
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstring>
#include <exception>
#include <limits>
#include <thread>

namespace fluidray {

namespace {

using detail::displacements;
[[noreturn]] void fail(const std::string& m) {
    detail::parallel_fail(m);
}
void check(int rc, const char* what) {
    detail::check_mpi(rc, what);
}

// Element counts per rank times `per`, checked against MPI's int counts.
std::vector<int> scaled_counts(const GlobalFrameInfo& info, int per) {
    std::vector<int> counts(info.rank_counts.size());
    double total = 0.0;
    for (std::size_t r = 0; r < counts.size(); ++r) {
        const double c = static_cast<double>(info.rank_counts[r]) * per;
        total += c;
        counts[r] = static_cast<int>(c);
    }
    if (total > static_cast<double>(std::numeric_limits<int>::max()))
        fail("the gathered frame has " + std::to_string(static_cast<long long>(total)) +
             " values per array, more than one MPI_Allgatherv can carry");
    return counts;
}

// Every rank's `mine` in rank order, on every rank (root < 0) or at `root` (empty elsewhere).
template <class T>
void gatherv(const std::vector<T>& mine, std::vector<T>& all, const std::vector<int>& counts,
             MPI_Datatype type, const Communicator& comm, int root, const char* what) {
    const std::vector<int> displ = displacements(counts);
    all.resize(
        root < 0 || comm.rank == root ? static_cast<std::size_t>(displ.back() + counts.back()) : 0);
    if (root < 0)
        check(MPI_Allgatherv(mine.data(), static_cast<int>(mine.size()), type, all.data(),
                             counts.data(), displ.data(), type, comm.comm),
              what);
    else
        check(MPI_Gatherv(mine.data(), static_cast<int>(mine.size()), type, all.data(),
                          counts.data(), displ.data(), type, root, comm.comm),
              what);
}

} // namespace

ParticleFrame GatheredFrame::frame() const {
    ParticleFrame f;
    f.count = count;
    f.position = ArrayView::of(position.data(), 3);
    if (!velocity.empty()) f.velocity = ArrayView::of(velocity.data(), 3);
    if (!smoothing_length.empty()) f.smoothing_length = ArrayView::of(smoothing_length.data(), 1);
    f.constant_h = constant_h;
    if (!kind.empty()) f.kind = ArrayView::of(kind.data(), 1);
    if (!attribute_name.empty())
        f.attributes.push_back(
            {attribute_name, ArrayView::of(attribute.data(), attribute_components)});
    return f;
}

GatheredFrame gather_frame(const ParticleFrame& local, const std::string& attribute,
                           const Communicator& comm, int root) {
    Stopwatch watch;
    GatheredFrame g;
    const std::size_t n = local.count;
    const NamedArray* attr = attribute.empty() ? nullptr : local.find_attribute(attribute);

    // 1. Who has what; ranks with particles must agree (every rank throws alike).
    const GlobalFrameInfo info = global_frame_info(local, attribute, comm);
    g.count = root < 0 || comm.rank == root ? info.particles : 0;
    if (info.particles == 0) {
        g.gather_s = watch.seconds();
        return g; // no particles anywhere; the caller decides what an empty frame means
    }
    g.constant_h = info.constant_h;
    if (!attribute.empty() && info.has_attribute) {
        g.attribute_name = attribute;
        g.attribute_components = info.attribute_components;
    }

    // 3. Pack this rank's owned particles (converted to double, which is exact) and gather.
    std::vector<double> buf;
    auto pack = [&](const ArrayView& v, int comps) {
        buf.resize(n * static_cast<std::size_t>(comps));
        for (std::size_t i = 0; i < n; ++i)
            for (int c = 0; c < comps; ++c)
                buf[i * comps + c] = v.get(i, c);
    };
    auto gather = [&](std::vector<double>& out, int comps, const char* what) {
        if (!comm.mpi) {
            out = buf;
            return;
        }
        gatherv(buf, out, scaled_counts(info, comps), MPI_DOUBLE, comm, root, what);
    };
    pack(local.position, 3);
    gather(g.position, 3, "the gather of positions");
    if (info.has_velocity) {
        pack(local.velocity, 3);
        gather(g.velocity, 3, "the gather of velocities");
    }
    if (info.has_h) {
        pack(local.smoothing_length, 1);
        gather(g.smoothing_length, 1, "the gather of smoothing lengths");
    }
    if (!g.attribute_name.empty()) {
        pack(attr != nullptr ? attr->view : ArrayView{}, g.attribute_components);
        if (attr == nullptr) buf.clear();
        gather(g.attribute, g.attribute_components, "the gather of the attribute");
    }
    if (info.has_kind) {
        std::vector<int32_t> kinds(n);
        for (std::size_t i = 0; i < n; ++i)
            kinds[i] = static_cast<int32_t>(local.kind.get_int(i));
        if (comm.mpi)
            gatherv(kinds, g.kind, scaled_counts(info, 1), MPI_INT32_T, comm, root,
                    "the gather of kinds");
        else
            g.kind = std::move(kinds);
    }
    g.gather_s = watch.seconds();
    return g;
}

namespace {

// A SurfaceModel as bytes (same machine type on every rank), for the broadcast from rank 0.
class ModelBytes {
  public:
    std::vector<unsigned char> bytes;
    std::size_t at = 0;

    template <class T> void put(const T& v) {
        const auto* p = reinterpret_cast<const unsigned char*>(&v);
        bytes.insert(bytes.end(), p, p + sizeof(T));
    }
    template <class T> void put(const std::vector<T>& v) {
        put(v.size());
        const auto* p = reinterpret_cast<const unsigned char*>(v.data());
        bytes.insert(bytes.end(), p, p + v.size() * sizeof(T));
    }
    void put(const std::string& s) { put(std::vector<char>(s.begin(), s.end())); }
    template <class T> void get(T& v) {
        std::memcpy(static_cast<void*>(&v), bytes.data() + at, sizeof(T));
        at += sizeof(T);
    }
    template <class T> void get(std::vector<T>& v) {
        std::size_t n = 0;
        get(n);
        v.resize(n);
        if (n > 0) std::memcpy(static_cast<void*>(v.data()), bytes.data() + at, n * sizeof(T));
        at += n * sizeof(T);
    }
    void get(std::string& s) {
        std::vector<char> c;
        get(c);
        s.assign(c.begin(), c.end());
    }

    // Every field, in one order for both directions.
    template <class Io> static void fields(SurfaceModel& m, Io&& io) {
        io(m.origin);
        io(m.h_avg);
        io(m.iso);
        io(m.centre);
        io(m.G);
        io(m.bounds);
        io(m.coeff);
        io(m.source_index);
        io(m.attribute_name);
        io(m.attribute);
        io(m.inner_centre);
        io(m.inner_radius);
        auto& st = m.stats;
        io(st.particles);
        io(st.thick_particles);
        io(st.inner_particles);
        io(st.boundary_particles);
        io(st.isolated_particles);
        io(st.components);
        io(st.degenerate_kernels);
        io(st.kinds_from_solver);
        io(st.neighbours_from_solver);
        io(st.scaling_fit);
        io(st.scaling_coeffs);
        io(st.total_s);
        std::size_t stages = st.stage_s.size();
        io(stages);
        st.stage_s.resize(stages);
        for (auto& t : st.stage_s) {
            io(t.name);
            io(t.seconds);
        }
    }
};

// Rank 0's model on every rank.
void broadcast_model(SurfaceModel& m, const Communicator& comm) {
    ModelBytes b;
    if (comm.rank == 0) ModelBytes::fields(m, [&](const auto& v) { b.put(v); });
    uint64_t size = b.bytes.size();
    check(MPI_Bcast(&size, 1, MPI_UINT64_T, 0, comm.comm), "MPI_Bcast of the model size");
    b.bytes.resize(static_cast<std::size_t>(size));
    for (uint64_t off = 0; off < size;) { // in pieces MPI's int counts can carry
        const int piece = static_cast<int>(std::min<uint64_t>(size - off, 1u << 30));
        check(MPI_Bcast(b.bytes.data() + off, piece, MPI_BYTE, 0, comm.comm),
              "MPI_Bcast of the model");
        off += static_cast<uint64_t>(piece);
    }
    if (comm.rank != 0) ModelBytes::fields(m, [&](auto& v) { b.get(v); });
}

// Waits until rank 0 reaches the same barrier, sleeping between tests, so that a waiting rank
// leaves its core to rank 0's threads (a blocking collective would spin on it).
void wait_for_root(const Communicator& comm) {
    MPI_Request req;
    check(MPI_Ibarrier(comm.comm, &req), "MPI_Ibarrier");
    if (comm.rank == 0) {
        check(MPI_Wait(&req, MPI_STATUS_IGNORE), "MPI_Wait");
        return;
    }
    for (int done = 0;;) {
        check(MPI_Test(&req, &done, MPI_STATUS_IGNORE), "MPI_Test");
        if (done) return;
        std::this_thread::sleep_for(std::chrono::microseconds(200));
    }
}

} // namespace

bool small_frame(std::size_t particles, const Communicator& comm) {
    return comm.parallel() && particles > 0 &&
           particles < kSmallFramePerRank * static_cast<std::size_t>(comm.size);
}

SurfaceModel preprocess_at_root(const ParticleFrame& local, const PreprocessConfig& config,
                                const Communicator& comm, double* gather_s) {
    if (!comm.parallel()) return preprocess(local, config);
    GatheredFrame g;
    all_or_none(comm, [&] { g = gather_frame(local, config.attribute, comm, 0); });
    PreprocessConfig cfg = config;
    if (cfg.threads > 0) cfg.threads *= comm.node_ranks;
    SurfaceModel m;
    std::exception_ptr failure; // rank 0's, passed on after the others stopped waiting
    if (comm.rank == 0) {
        try {
            m = preprocess(g.frame(), cfg);
        } catch (...) {
            failure = std::current_exception();
        }
    }
    wait_for_root(comm);
    all_or_none(comm, [&] {
        if (failure) std::rethrow_exception(failure);
    });
    Stopwatch watch;
    broadcast_model(m, comm);
    if (gather_s != nullptr) *gather_s = g.gather_s + watch.seconds();
    return m;
}

std::vector<PixelRegion> rank_regions(int width, int height, int rank, int size) {
    std::vector<PixelRegion> out;
    if (width <= 0 || height <= 0 || size <= 0) return out;
    const int bands = std::min(height, 4 * size);
    for (int b = rank; b < bands; b += size) {
        PixelRegion r;
        r.x0 = 0;
        r.x1 = width;
        r.y0 = static_cast<int>(static_cast<long long>(b) * height / bands);
        r.y1 = static_cast<int>(static_cast<long long>(b + 1) * height / bands);
        if (r.y1 > r.y0) out.push_back(r);
    }
    return out;
}

Image render_distributed(const Scene& scene, const Camera& camera, const RenderConfig& config,
                         const Communicator& comm, DistributedRenderStats* stats, bool depth) {
    DistributedRenderStats local;
    if (!comm.parallel()) {
        Image img = render(scene, camera, config, &local.render);
        if (!depth) img.depth.clear();
        if (stats != nullptr) *stats = local;
        return img;
    }
    const int w = config.width, h = config.height;
    // 1. Render this rank's bands (each into an image of the band's size) and pack their rows;
    // a failure anywhere stops every rank before the gathers below.
    std::vector<uint8_t> rgba;
    std::vector<float> dep;
    all_or_none(comm, [&] {
        for (const PixelRegion& r : rank_regions(w, h, comm.rank, comm.size)) {
            RenderStats s;
            const Image part = render_region(scene, camera, config, r, &s);
            local.render.settings = s.settings; // every band the same (one model, one view)
            local.render.render_s += s.render_s;
            local.render.rays += s.rays;
            local.render.secondary_rays += s.secondary_rays;
            local.render.kernels_gathered += s.kernels_gathered;
            local.render.samples += s.samples;
            local.render.full_pass_rays += s.full_pass_rays;
            rgba.insert(rgba.end(), part.rgba.begin(), part.rgba.end());
            if (depth) {
                if (part.depth.size() != part.rgba.size() / 4)
                    fail("render returned no depth channel to gather");
                dep.insert(dep.end(), part.depth.begin(), part.depth.end());
            }
        }
    });
    // 2. Counters: sums, and the slowest rank's render time.
    uint64_t counts[5] = {local.render.rays, local.render.secondary_rays,
                          local.render.kernels_gathered, local.render.samples,
                          local.render.full_pass_rays};
    uint64_t sums[5] = {0, 0, 0, 0, 0};
    double slowest = 0.0;
    check(MPI_Reduce(counts, sums, 5, MPI_UINT64_T, MPI_SUM, 0, comm.comm),
          "MPI_Reduce of counters");
    check(MPI_Reduce(&local.render.render_s, &slowest, 1, MPI_DOUBLE, MPI_MAX, 0, comm.comm),
          "MPI_Reduce of render times");

    // 3. Pixels to rank 0, in rank order; rank 0 knows every rank's bands.
    Stopwatch watch;
    std::vector<int> byte_counts, byte_displ;
    const long long row_bytes = 4LL * w;
    if (comm.rank == 0) {
        byte_counts.resize(static_cast<std::size_t>(comm.size));
        long long total = 0;
        for (int q = 0; q < comm.size; ++q) {
            long long rows = 0;
            for (const PixelRegion& r : rank_regions(w, h, q, comm.size))
                rows += r.y1 - r.y0;
            byte_counts[static_cast<std::size_t>(q)] = static_cast<int>(rows * row_bytes);
            total += rows * row_bytes;
        }
        if (total != row_bytes * h) fail("row bands do not cover the image");
        byte_displ = displacements(byte_counts);
    }
    std::vector<uint8_t> all(comm.rank == 0 ? static_cast<std::size_t>(row_bytes) * h : 0);
    check(MPI_Gatherv(rgba.data(), static_cast<int>(rgba.size()), MPI_BYTE, all.data(),
                      byte_counts.data(), byte_displ.data(), MPI_BYTE, 0, comm.comm),
          "MPI_Gatherv of pixels");
    std::vector<float> all_depth;
    if (depth) {
        std::vector<int> dc, dd;
        for (int c : byte_counts)
            dc.push_back(c / 4);
        dd = displacements(dc.empty() ? std::vector<int>{0} : dc);
        all_depth.resize(comm.rank == 0 ? static_cast<std::size_t>(w) * h : 0);
        check(MPI_Gatherv(dep.data(), static_cast<int>(dep.size()), MPI_FLOAT, all_depth.data(),
                          dc.data(), dd.data(), MPI_FLOAT, 0, comm.comm),
              "MPI_Gatherv of depth");
    }
    local.gather_s = watch.seconds();

    Image img;
    if (comm.rank != 0) return img;
    img.width = w;
    img.height = h;
    img.rgba.resize(static_cast<std::size_t>(row_bytes) * h);
    if (depth) img.depth.resize(static_cast<std::size_t>(w) * h);
    for (int q = 0; q < comm.size; ++q) {
        std::size_t offset = static_cast<std::size_t>(byte_displ[static_cast<std::size_t>(q)]);
        for (const PixelRegion& r : rank_regions(w, h, q, comm.size)) {
            const std::size_t bytes = static_cast<std::size_t>((r.y1 - r.y0) * row_bytes);
            std::memcpy(img.rgba.data() + static_cast<std::size_t>(r.y0 * row_bytes),
                        all.data() + offset, bytes);
            if (depth)
                std::memcpy(img.depth.data() + static_cast<std::size_t>(r.y0) * w,
                            all_depth.data() + offset / 4, bytes);
            offset += bytes;
        }
    }
    if (stats != nullptr) {
        stats->render = local.render;
        stats->render.rays = sums[0];
        stats->render.secondary_rays = sums[1];
        stats->render.kernels_gathered = sums[2];
        stats->render.samples = sums[3];
        stats->render.full_pass_rays = sums[4];
        stats->render.render_s = slowest;
        stats->render.kernels_per_ray_mean =
            sums[0] > 0 ? static_cast<double>(sums[2]) / static_cast<double>(sums[0]) : 0.0;
        stats->render.samples_per_ray_mean =
            sums[0] > 0 ? static_cast<double>(sums[3]) / static_cast<double>(sums[0]) : 0.0;
        stats->gather_s = local.gather_s;
    }
    return img;
}

} // namespace fluidray
