// preprocess(): the stages of paper §4.2 in order, each timed, from a ParticleFrame to the
// SurfaceModel; attach_attribute() swaps the colour-mapped attribute without re-running them.
#include "core/periodic.hpp"
#include "core/timing.hpp"
#include "fluidray/error.hpp"
#include "fluidray/preprocess.hpp"
#include "preprocess/boundary.hpp"
#include "preprocess/components.hpp"
#include "preprocess/grid.hpp"
#include "preprocess/hooks.hpp"
#include "preprocess/rows.hpp"
#include "preprocess/smoothing.hpp"
#include "preprocess/workspace.hpp"
#include <algorithm>
#include <cmath>
#include <cstring>
#include <limits>
#include <memory>
#include <omp.h>
#include <random>
#include <sstream>

namespace fluidray {

namespace {

using detail::HashGrid;
using detail::NeighbourSearch;
using detail::Workspace;

const char* const kStageNames[] = {"grid",      "boundary", "regroup", "components",
                                   "smoothing", "scaling",  "kernels", "density"};

// Sets the OpenMP thread count for the duration of one call.
class ThreadScope {
  public:
    explicit ThreadScope(int threads) : saved_(omp_get_max_threads()), set_(threads > 0) {
        if (set_) omp_set_num_threads(threads);
    }
    ~ThreadScope() {
        if (set_) omp_set_num_threads(saved_);
    }
    ThreadScope(const ThreadScope&) = delete;
    ThreadScope& operator=(const ThreadScope&) = delete;

  private:
    int saved_;
    bool set_;
};

void check_config(const PreprocessConfig& c) {
    auto positive = [](double v, const char* name) {
        if (!(v > 0.0) || !std::isfinite(v))
            throw Error(Stage::Input, std::string("PreprocessConfig.") + name +
                                          " must be a positive finite number");
    };
    positive(c.iso, "iso");
    positive(c.r_boundary, "r_boundary");
    positive(c.r_component, "r_component");
    positive(c.r_smooth, "r_smooth");
    positive(c.k_r, "k_r");
    positive(c.v_max, "v_max");
    positive(c.k_n, "k_n");
    positive(c.inner_radius, "inner_radius");
    if (!(c.lambda >= 0.0 && c.lambda <= 1.0) ||
        !(c.lambda_isolated >= 0.0 && c.lambda_isolated <= 1.0))
        throw Error(Stage::Input, "PreprocessConfig.lambda and lambda_isolated must be in [0, 1]");
    if (!(c.com_offset >= 0.0) || !std::isfinite(c.com_offset))
        throw Error(Stage::Input, "PreprocessConfig.com_offset must be >= 0");
    if (c.h_avg < 0.0 || !std::isfinite(c.h_avg))
        throw Error(Stage::Input, "PreprocessConfig.h_avg must be >= 0 (0 = from the frame)");
    if (c.fixed_origin && !c.origin.allFinite())
        throw Error(Stage::Input, "PreprocessConfig.origin must be finite");
}

// Scalar value of an attribute at frame index i; vectors by magnitude.
double attribute_value(const ArrayView& v, std::size_t i) {
    if (v.components == 1) return v.get(i);
    double s = 0.0;
    for (int c = 0; c < v.components; ++c) {
        const double a = v.get(i, c);
        s += a * a;
    }
    return std::sqrt(s);
}

const NamedArray& require_attribute(const ParticleFrame& frame, const std::string& name) {
    const NamedArray* a = frame.find_attribute(name);
    if (a) return *a;
    std::ostringstream s;
    s << "attribute '" << name << "' not found in the frame (available:";
    if (frame.attributes.empty()) s << " none";
    for (const auto& b : frame.attributes)
        s << " '" << b.name << "'";
    s << ")";
    throw Error(Stage::Input, s.str());
}

void fill_attribute(SurfaceModel& model, const NamedArray& a) {
    model.attribute_name = a.name;
    model.attribute.resize(model.source_index.size());
    for (std::size_t k = 0; k < model.source_index.size(); ++k)
        model.attribute[k] = static_cast<float>(attribute_value(a.view, model.source_index[k]));
}

// Copies the frame (owned + ghosts) into the workspace, relative to the origin, in double.
void load(const ParticleFrame& frame, const PreprocessConfig& config, Workspace& ws) {
    const std::size_t n = frame.total(), owned = frame.count;
    const auto N = static_cast<int64_t>(n);
    if (config.fixed_origin) {
        ws.origin = config.origin;
    } else {
        Eigen::Vector3d lo = Eigen::Vector3d::Constant(std::numeric_limits<double>::infinity());
        Eigen::Vector3d hi = -lo;
        for (std::size_t i = 0; i < owned; ++i) {
            const Eigen::Vector3d p = frame.position.vec3(i);
            lo = lo.cwiseMin(p);
            hi = hi.cwiseMax(p);
        }
        ws.origin = 0.5 * (lo + hi);
    }
    ws.x.resize(n);
    ws.v.resize(n);
    ws.h.resize(n);
    ws.kind.resize(n);
    ws.ghost.resize(n);
    ws.source.resize(n);
    const bool has_v = !frame.velocity.empty(), has_kind = !frame.kind.empty();
#pragma omp parallel for schedule(dynamic, 4096)
    for (int64_t ii = 0; ii < N; ++ii) {
        const auto i = static_cast<std::size_t>(ii);
        ws.x[i] = frame.position.vec3(i) - ws.origin;
        ws.v[i] = has_v ? frame.velocity.vec3(i) : Eigen::Vector3d::Zero();
        ws.h[i] = frame.h(i);
        ws.kind[i] = has_kind ? static_cast<int32_t>(frame.kind.get_int(i)) : 0;
        ws.ghost[i] = i >= owned;
        ws.source[i] = static_cast<uint32_t>(i);
    }
    if (config.h_avg > 0.0) {
        ws.h_avg = config.h_avg;
    } else {
        // Owned particles only: ghosts are counted by the rank that owns them.
        double s = 0.0;
        for (std::size_t i = 0; i < owned; ++i)
            s += ws.h[i];
        ws.h_avg = s / static_cast<double>(owned);
    }
}

// Thick particles first, then inner ones, each in ascending frame order.
void regroup(Workspace& ws, const std::vector<uint8_t>& thick, std::vector<uint32_t>& to_ws) {
    const std::size_t n = ws.size();
    std::vector<uint32_t> perm;
    perm.reserve(n);
    for (std::size_t i = 0; i < n; ++i)
        if (thick[i]) perm.push_back(static_cast<uint32_t>(i));
    ws.n_thick = perm.size();
    for (std::size_t i = 0; i < n; ++i)
        if (!thick[i]) perm.push_back(static_cast<uint32_t>(i));
    auto apply = [&](auto& a) {
        std::remove_reference_t<decltype(a)> b(n);
        const auto N = static_cast<int64_t>(n);
#pragma omp parallel for schedule(static)
        for (int64_t k = 0; k < N; ++k)
            b[static_cast<std::size_t>(k)] = a[perm[k]];
        a.swap(b);
    };
    apply(ws.x);
    apply(ws.v);
    apply(ws.h);
    apply(ws.kind);
    apply(ws.neighbours_h);
    apply(ws.ghost);
    apply(ws.source);
    to_ws.assign(n, 0);
    for (std::size_t k = 0; k < n; ++k)
        to_ws[ws.source[k]] = static_cast<uint32_t>(k);
}

// Up to scaling_samples owned inner particles: those with the smallest sample_key (a hash of
// the position and the seed), so that the choice does not depend on the particles' order or
// on how they are distributed over MPI ranks; in key order (ties by index), with their keys
// and their neighbours j != i within h_i as CSR.
void scaling_sample(const Workspace& ws, const NeighbourSearch& search,
                    const PreprocessConfig& config, std::vector<uint32_t>& sample,
                    std::vector<uint64_t>& keys, std::vector<uint32_t>& offset,
                    std::vector<uint32_t>& index) {
    std::vector<std::pair<uint64_t, uint32_t>> pool;
    for (std::size_t i = ws.n_thick; i < ws.size(); ++i)
        if (!ws.ghost[i])
            pool.push_back({detail::sample_key(ws.x[i], config.seed), static_cast<uint32_t>(i)});
    const std::size_t want =
        std::min(pool.size(), static_cast<std::size_t>(std::max(0, config.scaling_samples)));
    if (want < pool.size())
        std::nth_element(pool.begin(), pool.begin() + static_cast<std::ptrdiff_t>(want),
                         pool.end());
    pool.resize(want);
    std::sort(pool.begin(), pool.end());
    sample.resize(want);
    keys.resize(want);
    for (std::size_t k = 0; k < want; ++k)
        keys[k] = pool[k].first, sample[k] = pool[k].second;

    const std::size_t m = sample.size();
    std::vector<std::vector<uint32_t>> lists(m);
#pragma omp parallel for schedule(dynamic, 16)
    for (int64_t ss = 0; ss < static_cast<int64_t>(m); ++ss) {
        const uint32_t i = sample[static_cast<std::size_t>(ss)];
        auto& l = lists[static_cast<std::size_t>(ss)];
        search.for_each_within(i, ws.h[i], [&](uint32_t j, double) {
            if (j != i) l.push_back(j);
        });
    }
    offset.assign(m + 1, 0);
    for (std::size_t s = 0; s < m; ++s)
        offset[s + 1] = offset[s] + static_cast<uint32_t>(lists[s].size());
    index.clear();
    index.reserve(offset[m]);
    for (const auto& l : lists)
        index.insert(index.end(), l.begin(), l.end());
}

} // namespace

uint64_t detail::sample_key(const Eigen::Vector3d& x, uint64_t seed) {
    // splitmix64 over the bit patterns of the coordinates.
    auto mix = [](uint64_t z) {
        z += 0x9e3779b97f4a7c15ULL;
        z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ULL;
        z = (z ^ (z >> 27)) * 0x94d049bb133111ebULL;
        return z ^ (z >> 31);
    };
    uint64_t h = mix(seed);
    for (int c = 0; c < 3; ++c) {
        uint64_t bits;
        std::memcpy(&bits, &x[c], sizeof bits);
        h = mix(h ^ bits);
    }
    return h;
}

SurfaceModel preprocess(const ParticleFrame& frame, const PreprocessConfig& config) {
    return detail::preprocess_with(frame, config, nullptr);
}

SurfaceModel detail::preprocess_with(const ParticleFrame& input, const PreprocessConfig& config,
                                     PreprocessHooks* hooks) {
    Stopwatch total;
    check_config(config);
    ThreadScope threads(config.threads);
    SurfaceModel model;
    model.iso = static_cast<float>(config.iso);
    PreprocessStats& st = model.stats;

    // An empty frame is a valid (empty) model: a rank may own no particles for a while. With
    // hooks (distributed) the stages still run, on the halo alone, so that this rank takes part
    // in every exchange the others make.
    if (input.count == 0 && hooks == nullptr) {
        model.h_avg = static_cast<float>(config.h_avg > 0.0 ? config.h_avg : input.constant_h);
        for (const char* name : kStageNames)
            st.stage_s.push_back({name, 0.0});
        if (!config.attribute.empty()) model.attribute_name = config.attribute;
        st.total_s = total.seconds();
        return model;
    }

    StageTimer timer(st.stage_s);

    // --- Build search structure ---
    // A halo frame (hooks) holds copies of other ranks' particles, which may coincide with
    // owned ones; the solver's own ghosts must not (ValidateOptions::distinct_ghosts).
    ValidateOptions checks;
    checks.distinct_ghosts = hooks == nullptr;
    if (!config.validated) validate(input, checks);
    // Periodic images are left out: a periodic face is closed, at every rank count. With
    // hooks the caller has left them out already, as its exchanges index the frame it holds.
    const FrameWithoutImages closed(input, config.attribute);
    if (hooks != nullptr && closed.dropped() > 0)
        throw Error(Stage::Parallel, ErrorCode::Unknown,
                    "distributed preprocessing was given periodic images; leave them out first "
                    "(FrameWithoutImages)");
    const ParticleFrame& frame = closed.frame();
    if (frame.total() >= std::numeric_limits<uint32_t>::max())
        throw Error(Stage::Input, "frames hold at most 2^32-2 particles per rank");
    const NamedArray* attr =
        config.attribute.empty() ? nullptr : &require_attribute(frame, config.attribute);
    Workspace ws;
    load(frame, config, ws);
    const std::size_t n = ws.size();
    st.particles = frame.count;
    st.kinds_from_solver = !frame.kind.empty();
    const bool rows = config.use_solver_neighbours && !frame.neighbour_offsets.empty();
    st.neighbours_from_solver = rows;
    std::unique_ptr<detail::SolverRows> solver_rows;
    if (rows) solver_rows = std::make_unique<detail::SolverRows>(frame);
    // With solver rows for every particle (no ghosts) the all-particle grid is not needed.
    const bool need_grid = !rows || frame.ghost_count > 0;
    auto grid = std::make_unique<HashGrid>();
    if (need_grid) *grid = HashGrid(ws.x, ws.h_avg);
    timer.stage("grid");

    // --- Determine thick boundary ---
    std::vector<uint8_t> thick;
    {
        NeighbourSearch search(ws.x, grid.get());
        if (rows)
            search.use_rows(solver_rows->offsets(), solver_rows->indices(), frame.count, nullptr,
                            nullptr);
        detail::classify_boundary(ws, search, st.kinds_from_solver, config, thick);
    }
    if (hooks) hooks->after_boundary(ws, thick);
    timer.stage("boundary");

    // --- Regroup and update search structures ---
    std::vector<uint32_t> to_ws;
    regroup(ws, thick, to_ws);
    // The cells do not change: renumber the grid instead of hashing again.
    const HashGrid thick_grid =
        need_grid ? HashGrid(*grid, ws.x, to_ws, ws.n_thick) : HashGrid(ws.x, ws.h_avg, ws.n_thick);
    if (need_grid) *grid = HashGrid(*grid, ws.x, to_ws, n);
    NeighbourSearch search(ws.x, grid.get());
    if (rows)
        search.use_rows(solver_rows->offsets(), solver_rows->indices(), frame.count,
                        ws.source.data(), to_ws.data());
    timer.stage("regroup");

    // --- Connected components ---
    detail::connected_components(ws, thick_grid, config);
    if (hooks) hooks->after_components(ws);
    timer.stage("components");

    // --- Smooth particle positions (and cache neighbourhoods) ---
    detail::smooth_positions(ws, search, config);
    if (hooks) hooks->after_smoothing(ws);
    timer.stage("smoothing");

    // --- Kernel scaling factors ---
    std::vector<uint32_t> sample, sample_off, sample_idx;
    std::vector<uint64_t> sample_keys;
    scaling_sample(ws, search, config, sample, sample_keys, sample_off, sample_idx);
    const std::vector<double> sample_ks =
        detail::sample_scaling_factors(ws, sample, sample_off, sample_idx);
    std::vector<double> sample_h(sample.size());
    for (std::size_t k = 0; k < sample.size(); ++k)
        sample_h[k] = ws.h[sample[k]];
    detail::ScalingCurve curve;
    if (hooks) {
        curve = hooks->fit_scaling(ws, sample_keys, sample_h, sample_ks, config);
    } else {
        double h_min = std::numeric_limits<double>::infinity(), h_max = 0.0;
        for (std::size_t i = 0; i < n; ++i)
            if (!ws.ghost[i]) h_min = std::min(h_min, ws.h[i]), h_max = std::max(h_max, ws.h[i]);
        curve = detail::fit_scaling_pairs(sample_h, sample_ks, ws.h_avg, h_min, h_max, config);
    }
    st.scaling_fit = curve.fit;
    st.scaling_coeffs = curve.coeffs;
    timer.stage("scaling");

    // --- Anisotropic kernels ---
    detail::compute_kernels(ws, curve, config);
    if (hooks) hooks->after_kernels(ws);
    timer.stage("kernels");

    // --- Densities, bounds and the thick part of the model ---
    detail::compute_density_and_model(ws, config, model);

    // Inner spheres: original positions, owned particles only.
    model.origin = ws.origin;
    model.h_avg = static_cast<float>(ws.h_avg);
    model.iso = static_cast<float>(config.iso);
    model.inner_centre.clear();
    model.inner_radius.clear();
    for (std::size_t i = ws.n_thick; i < n; ++i) {
        if (ws.ghost[i]) continue;
        model.inner_centre.push_back(ws.x[i].cast<float>());
        model.inner_radius.push_back(static_cast<float>(config.inner_radius * ws.h[i]));
    }
    if (attr) fill_attribute(model, *attr);
    timer.stage("density");

    // --- Statistics over owned particles ---
    std::vector<uint8_t> seen(ws.n_thick, 0);
    for (std::size_t i = 0; i < n; ++i) {
        if (ws.ghost[i]) continue;
        st.boundary_particles += detail::is_boundary_kind(ws.kind[i]);
        st.isolated_particles += ws.kind[i] == static_cast<int32_t>(Kind::Isolated);
        if (i < ws.n_thick) {
            const auto c = static_cast<std::size_t>(ws.component[i]);
            if (!seen[c]) ++st.components;
            seen[c] = 1;
            if (i < ws.degenerate.size() && ws.degenerate[i]) ++st.degenerate_kernels;
        }
    }
    st.thick_particles = model.thick_count();
    st.inner_particles = model.inner_count();
    st.total_s = total.seconds();
    return model;
}

void attach_attribute(SurfaceModel& model, const ParticleFrame& frame, const std::string& name) {
    if (name.empty()) {
        model.attribute_name.clear();
        model.attribute.clear();
        return;
    }
    const NamedArray& a = require_attribute(frame, name);
    if (a.view.empty() && !model.source_index.empty())
        throw Error(Stage::Input, "attribute '" + a.name + "' has no data");
    for (std::size_t k = 0; k < model.source_index.size(); ++k)
        if (model.source_index[k] >= frame.total()) {
            std::ostringstream m;
            m << "model.source_index[" << k << "] = " << model.source_index[k]
              << " but the frame has " << frame.total()
              << " particles (not the frame the model was built from?)";
            throw Error(Stage::Input, m.str());
        }
    fill_attribute(model, a);
}

} // namespace fluidray
