// Wall-clock timing of pipeline stages.
#pragma once
#include "fluidray/model.hpp"
#include <chrono>
#include <string>
#include <vector>

namespace fluidray {

// Seconds since construction or the last lap().
class Stopwatch {
  public:
    Stopwatch() : t0_(clock::now()) {}
    double seconds() const { return std::chrono::duration<double>(clock::now() - t0_).count(); }
    // Seconds of the steady clock since an arbitrary epoch: differences of two are durations.
    static double now_s() {
        return std::chrono::duration<double>(clock::now().time_since_epoch()).count();
    }
    double lap() {
        const auto t = clock::now();
        const double s = std::chrono::duration<double>(t - t0_).count();
        t0_ = t;
        return s;
    }

  private:
    using clock = std::chrono::steady_clock;
    clock::time_point t0_;
};

// Records one StageTime per stage: call stage("name") when each stage ends.
class StageTimer {
  public:
    explicit StageTimer(std::vector<StageTime>& out) : out_(out) {}
    void stage(const std::string& name) { out_.push_back({name, watch_.lap()}); }

  private:
    std::vector<StageTime>& out_;
    Stopwatch watch_;
};

} // namespace fluidray
