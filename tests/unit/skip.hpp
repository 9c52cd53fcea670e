// Skipping a test case whose input is not in the repository (docs/TESTING.md, "Skips"): the
// case says why and returns, and the executable then exits with 77, which ctest's
// SKIP_RETURN_CODE reports as skipped rather than passed. Under CI (the CI variable set) a
// missing input is a failure instead: CI is where every input must be present.
#pragma once
#include <catch2/catch.hpp>

#include <cstdlib>

namespace fluidray_test {
// The exit status of a run that skipped something and failed nothing (the one code of every
// test script that can skip).
constexpr int skip_exit_code = 77;
// Set by FLUIDRAY_SKIP; read by catch_main.cpp.
inline bool& skipped() {
    static bool flag = false;
    return flag;
}
} // namespace fluidray_test

// In a TEST_CASE body: skips the rest of it (or fails under CI) with the message.
#define FLUIDRAY_SKIP(message)                                                                 \
    do {                                                                                       \
        if (std::getenv("CI") != nullptr)                                                      \
            FAIL(message << " (CI is set: a missing input is a failure, not a skip)");         \
        WARN("skipped: " << message);                                                          \
        fluidray_test::skipped() = true;                                                       \
        return;                                                                                \
    } while (false)
