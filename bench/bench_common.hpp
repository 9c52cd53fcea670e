// bench_common.hpp — shared by every benchmark program: CPU and wall clocks, the machine facts
// each JSON records (nproc, CPU model, load average at start and end), interleaved timing of
// variants (ABAB...) so that their ratio is measured under the same load, and JSON output.
#pragma once
#include <algorithm>
#include <chrono>
#include <ctime>
#include <filesystem>
#include <fstream>
#include <functional>
#include <iostream>
#include <nlohmann/json.hpp>
#include <omp.h>
#include <string>
#include <sys/resource.h>
#include <unistd.h>
#include <vector>

namespace bench {

// CPU seconds of the whole process (all threads): on a shared, oversubscribed machine the
// wall clock overstates the work; cpu_s / threads estimates the wall time on idle cores.
inline double process_cpu_s() {
    timespec ts;
    clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &ts);
    return double(ts.tv_sec) + 1e-9 * double(ts.tv_nsec);
}

// CPU seconds of the child processes that have ended and been waited for (the workers of the
// benchmarks that measure in fresh processes: their CPU time is the run's).
inline double children_cpu_s() {
    rusage u{};
    getrusage(RUSAGE_CHILDREN, &u);
    return double(u.ru_utime.tv_sec + u.ru_stime.tv_sec) +
           1e-6 * double(u.ru_utime.tv_usec + u.ru_stime.tv_usec);
}

// CPU seconds of the calling thread (for single-threaded micro-benchmarks).
inline double thread_cpu_s() {
    timespec ts;
    clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
    return double(ts.tv_sec) + 1e-9 * double(ts.tv_nsec);
}

inline double wall_s() {
    return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch())
        .count();
}

// The 1-, 5- and 15-minute load averages (empty when /proc/loadavg is unreadable).
inline std::vector<double> load_average() {
    std::ifstream f("/proc/loadavg");
    std::vector<double> l(3);
    if (!(f >> l[0] >> l[1] >> l[2])) return {};
    return l;
}

inline std::string cpu_model() {
    std::ifstream f("/proc/cpuinfo");
    for (std::string line; std::getline(f, line);)
        if (line.rfind("model name", 0) == 0) {
            const auto colon = line.find(':');
            if (colon != std::string::npos) {
                const auto start = line.find_first_not_of(' ', colon + 1);
                return start == std::string::npos ? "" : line.substr(start);
            }
        }
    return "unknown";
}

// Created when a benchmark starts; machine() at the end gives the machine facts and what the
// whole run cost, so every JSON says under which load its figures were taken.
class Session {
public:
    Session() : load_start_(load_average()), wall0_(wall_s()), cpu0_(process_cpu_s()) {
        const std::time_t now = std::time(nullptr);
        char buf[32];
        std::strftime(buf, sizeof buf, "%Y-%m-%dT%H:%M:%SZ", std::gmtime(&now));
        started_ = buf;
    }
    nlohmann::json machine() const {
        return {{"nproc", sysconf(_SC_NPROCESSORS_ONLN)},
                {"omp_threads", omp_get_max_threads()},
                {"cpu_model", cpu_model()},
                {"load_average_start", load_start_},
                {"load_average_end", load_average()},
                {"started_utc", started_},
                {"benchmark_wall_s", wall_s() - wall0_},
                {"benchmark_cpu_s", process_cpu_s() - cpu0_}};
    }

private:
    std::vector<double> load_start_;
    double wall0_, cpu0_;
    std::string started_;
};

// One timed call: wall and process CPU seconds.
struct Sample {
    double wall = 0, cpu = 0;
};

// The samples of one variant and their minima (the fastest run is the least disturbed one).
struct Series {
    std::vector<Sample> samples;
    double best_wall() const {
        double b = 1e300;
        for (const Sample& s : samples)
            b = std::min(b, s.wall);
        return samples.empty() ? 0.0 : b;
    }
    double best_cpu() const {
        double b = 1e300;
        for (const Sample& s : samples)
            b = std::min(b, s.cpu);
        return samples.empty() ? 0.0 : b;
    }
    nlohmann::json runs_json() const {
        nlohmann::json w = nlohmann::json::array(), c = nlohmann::json::array();
        for (const Sample& s : samples) {
            w.push_back(s.wall);
            c.push_back(s.cpu);
        }
        return {{"wall_s", w}, {"cpu_s", c}};
    }
};

// Runs the variants `repeat` times in turn (A B C A B C ...), so that a change of machine load
// during the run hits every variant alike and their ratio stays meaningful. Each variant
// returns its own sample (so it can time only the part that matters, e.g. without set-up).
inline std::vector<Series> interleaved(int repeat, const std::vector<std::function<Sample()>>& v) {
    std::vector<Series> out(v.size());
    for (int r = 0; r < std::max(repeat, 1); ++r)
        for (std::size_t i = 0; i < v.size(); ++i)
            out[i].samples.push_back(v[i]());
    return out;
}

// Times f() by the wall clock and the process CPU clock.
template <typename F> Sample timed(F&& f) {
    const double w0 = wall_s(), c0 = process_cpu_s();
    f();
    return {wall_s() - w0, process_cpu_s() - c0};
}

// Runs a benchmark's body and turns an exception (bad input, unwritable output) into one line
// on stderr and exit code 1 instead of a crash.
template <typename F> int guarded(const char* program, F&& body) {
    try {
        return body();
    } catch (const std::exception& e) {
        std::cerr << program << ": " << e.what() << "\n";
        return 1;
    }
}

inline double ratio(double num, double den) { return den > 0 ? num / den : 0.0; }

inline std::string results_path(const std::string& name) {
    return (std::filesystem::path(__FILE__).parent_path() / "results" / name).string();
}

// Prints the JSON and writes it to `out` ('' = stdout only); false when the file failed.
inline bool emit(const nlohmann::json& j, const std::string& out) {
    const std::string text = j.dump(2);
    std::cout << text << std::endl;
    if (out.empty()) return true;
    const auto dir = std::filesystem::path(out).parent_path();
    if (!dir.empty()) std::filesystem::create_directories(dir);
    std::ofstream f(out);
    f << text << "\n";
    f.close();
    if (!f) std::cerr << "bench: cannot write " << out << "\n";
    return bool(f);
}

} // namespace bench
