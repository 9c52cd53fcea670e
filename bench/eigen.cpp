// Benchmark: symmetric 3x3 eigen-decomposition, Eigen's iterative vs closed-form solver (raw
// and as fluidray wraps them, timed interleaved), on well-conditioned and near-degenerate
// covariances.
#include "bench_common.hpp"
#include "preprocess/eigen.hpp"
#include <CLI/CLI.hpp>
#include <Eigen/Dense>
#include <Eigen/Eigenvalues>
#include <random>

using namespace fluidray;

namespace {

Eigen::Matrix3d random_rotation(std::mt19937_64& rng) {
    std::normal_distribution<double> N;
    Eigen::Matrix3d A;
    for (int k = 0; k < 9; ++k)
        A(k) = N(rng);
    Eigen::HouseholderQR<Eigen::Matrix3d> qr(A);
    return qr.householderQ();
}

// A weighted covariance of points, formed as the pipeline does (relative to the particle, in
// units of h) or naively (absolute coordinates, one pass).
Eigen::Matrix3d covariance_of(const std::vector<Eigen::Vector3d>& p, const Eigen::Vector3d& centre,
                              double h, bool relative) {
    if (relative) {
        detail::WeightedCovariance acc;
        for (const auto& x : p)
            acc.add((x - centre) / h, 1.0);
        return acc.covariance() * h * h;
    }
    Eigen::Vector3d s = Eigen::Vector3d::Zero();
    Eigen::Matrix3d ss = Eigen::Matrix3d::Zero();
    for (const auto& x : p) {
        s += x;
        ss += x * x.transpose();
    }
    const double n = static_cast<double>(p.size());
    return ss / n - (s / n) * (s / n).transpose();
}

struct Result {
    double ns = 0, cpu_ns = 0, err = 0, orth = 0;
};

using Solve = void (*)(const Eigen::Matrix3d&, Eigen::Vector3d&, Eigen::Matrix3d&);

void iterative(const Eigen::Matrix3d& C, Eigen::Vector3d& s, Eigen::Matrix3d& R) {
    detail::symmetric_eigen(C, EigenSolver::Iterative, s, R);
}
void direct(const Eigen::Matrix3d& C, Eigen::Vector3d& s, Eigen::Matrix3d& R) {
    detail::symmetric_eigen(C, EigenSolver::Direct, s, R);
}
void raw_compute(const Eigen::Matrix3d& C, Eigen::Vector3d& s, Eigen::Matrix3d& R) {
    Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> es;
    es.compute(C);
    s = es.eigenvalues();
    R = es.eigenvectors();
}
void raw_direct(const Eigen::Matrix3d& C, Eigen::Vector3d& s, Eigen::Matrix3d& R) {
    Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> es;
    es.computeDirect(C);
    s = es.eigenvalues();
    R = es.eigenvectors();
}

// Times the solvers interleaved: each round runs every solver once over all matrices
// (A B C D A B C D ...), so a change of machine load hits them alike; ns per decomposition by
// the wall clock and by this thread's CPU clock. Then the accuracy of each.
std::vector<Result> measure(const std::vector<Eigen::Matrix3d>& Cs, const std::vector<Solve>& fs) {
    std::vector<Result> r(fs.size());
    std::vector<double> wall(fs.size(), 0.0), cpu(fs.size(), 0.0);
    Eigen::Vector3d s;
    Eigen::Matrix3d R;
    double sink = 0.0;
    const int rounds = std::max<int>(1, static_cast<int>(400000 / Cs.size()));
    for (int round = 0; round < rounds; ++round)
        for (std::size_t k = 0; k < fs.size(); ++k) {
            const double w0 = bench::wall_s(), c0 = bench::thread_cpu_s();
            for (const auto& C : Cs) {
                fs[k](C, s, R);
                sink += s(0) + R(0, 0);
            }
            wall[k] += bench::wall_s() - w0;
            cpu[k] += bench::thread_cpu_s() - c0;
        }
    const double calls = static_cast<double>(rounds) * static_cast<double>(Cs.size());
    for (std::size_t k = 0; k < fs.size(); ++k) {
        r[k].ns = 1e9 * wall[k] / calls;
        r[k].cpu_ns = 1e9 * cpu[k] / calls;
        for (const auto& C : Cs) {
            fs[k](C, s, R);
            const double scale = std::max(C.cwiseAbs().maxCoeff(), 1e-300);
            const double e = (C * R - R * s.asDiagonal()).cwiseAbs().maxCoeff() / scale;
            const double o =
                (R.transpose() * R - Eigen::Matrix3d::Identity()).cwiseAbs().maxCoeff();
            r[k].err = std::max(r[k].err, std::isfinite(e) ? e : 1e300);
            r[k].orth = std::max(r[k].orth, std::isfinite(o) ? o : 1e300);
        }
    }
    if (sink == 12345.678) std::cerr << sink; // keep the work
    return r;
}

nlohmann::json to_json(const Result& r) {
    return {{"ns", r.ns}, {"cpu_ns", r.cpu_ns}, {"error", r.err}, {"orthogonality", r.orth}};
}

int run(int argc, char** argv) {
    bench::Session session;
    CLI::App app{"Symmetric 3x3 eigen solvers: time and accuracy"};
    std::string out = bench::results_path("eigen.json");
    uint64_t seed = 1;
    int count = 20000;
    app.add_option("--out", out, "JSON output file");
    app.add_option("--seed", seed, "random seed");
    app.add_option("--count", count, "matrices per case")->check(CLI::Range(1, 10000000));
    CLI11_PARSE(app, argc, argv);

    std::mt19937_64 rng(seed);
    std::uniform_real_distribution<double> U(0.0, 1.0);
    const auto spectrum_case = [&](auto spectrum) {
        std::vector<Eigen::Matrix3d> Cs;
        for (int k = 0; k < count; ++k) {
            const Eigen::Matrix3d Q = random_rotation(rng);
            const Eigen::Vector3d l = spectrum();
            Cs.push_back(Q * l.asDiagonal() * Q.transpose());
        }
        return Cs;
    };
    std::vector<std::pair<std::string, std::vector<Eigen::Matrix3d>>> cases;
    cases.emplace_back("well_conditioned", spectrum_case([&] {
                           return Eigen::Vector3d(0.2 + 0.8 * U(rng), 0.2 + 0.8 * U(rng),
                                                  0.2 + 0.8 * U(rng));
                       }));
    cases.emplace_back("collinear", spectrum_case([&] {
                           return Eigen::Vector3d(0.1 + U(rng), 1e-14 * U(rng), 0.0);
                       }));
    cases.emplace_back("coplanar", spectrum_case([&] {
                           const double a = 0.1 + U(rng);
                           return Eigen::Vector3d(a, a * (0.5 + 0.5 * U(rng)), 1e-14 * U(rng));
                       }));
    cases.emplace_back("nearly_equal", spectrum_case([&] {
                           const double a = 0.1 + U(rng);
                           return Eigen::Vector3d(a, a * (1 - 1e-9 * U(rng)),
                                                  a * (1 - 1e-9 * U(rng)));
                       }));
    cases.emplace_back("two_equal", spectrum_case([&] {
                           const double a = 0.1 + U(rng);
                           return Eigen::Vector3d(a, a, a * 0.3 * U(rng));
                       }));
    // Neighbourhoods 1e6 away from the origin, h = 1: jittered lattice within h, covariance
    // formed relative to the particle in units of h (as the pipeline does).
    std::vector<Eigen::Matrix3d> offset_cases;
    double naive_err = 0.0, relative_err = 0.0;
    {
        std::normal_distribution<double> J(0.0, 0.05);
        for (int k = 0; k < count; ++k) {
            const Eigen::Vector3d centre(1e6 + U(rng), -1e6 + U(rng), 1e6 + U(rng));
            std::vector<Eigen::Vector3d> p;
            for (int a = -2; a <= 2; ++a)
                for (int b = -2; b <= 2; ++b)
                    for (int c = -2; c <= 2; ++c) {
                        const Eigen::Vector3d u(0.4 * a + J(rng), 0.4 * b + J(rng),
                                                0.4 * c + J(rng));
                        if (u.norm() <= 1.0) p.push_back(centre + u);
                    }
            offset_cases.push_back(covariance_of(p, centre, 1.0, true));
            if (k < 200) {
                // Reference: the same offsets at the origin.
                std::vector<Eigen::Vector3d> q;
                for (const auto& x : p)
                    q.push_back(x - centre);
                const Eigen::Matrix3d ref = covariance_of(q, Eigen::Vector3d::Zero(), 1.0, true);
                naive_err = std::max(
                    naive_err, (covariance_of(p, centre, 1.0, false) - ref).norm() / ref.norm());
                relative_err =
                    std::max(relative_err, (offset_cases.back() - ref).norm() / ref.norm());
            }
        }
    }
    cases.emplace_back("offset_1e6", offset_cases);

    nlohmann::json j;
    j["benchmark"] = "eigen";
    j["seed"] = seed;
    j["matrices_per_case"] = count;
    j["error_definition"] =
        "max over matrices of max|C R - R Sigma| / max|C|; orthogonality max|R^T R - I|";
    j["offset_1e6_covariance_error"] = {{"naive_absolute_one_pass", naive_err},
                                        {"relative_units_of_h", relative_err}};
    for (const auto& [name, Cs] : cases) {
        const std::vector<Result> r = measure(Cs, {iterative, direct, raw_compute, raw_direct});
        j["cases"].push_back({{"name", name},
                              {"iterative", to_json(r[0])},
                              {"direct", to_json(r[1])},
                              {"eigen_compute_raw", to_json(r[2])},
                              {"eigen_computeDirect_raw", to_json(r[3])},
                              {"time_ratio_iterative_over_direct", r[0].ns / r[1].ns},
                              {"cpu_ratio_iterative_over_direct", r[0].cpu_ns / r[1].cpu_ns},
                              {"time_ratio_raw", r[2].ns / r[3].ns},
                              {"cpu_ratio_raw", r[2].cpu_ns / r[3].cpu_ns}});
    }
    j["machine"] = session.machine();
    return bench::emit(j, out) ? 0 : 1;
}
} // namespace

int main(int argc, char** argv) {
    return bench::guarded("bench_eigen", [&] { return run(argc, argv); });
}
