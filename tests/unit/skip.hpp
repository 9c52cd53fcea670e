// Which build the tests run in, and skips. A test case whose input is not in the repository
// skips (docs/TESTING.md, "Skips"): it says why and returns, and the executable then exits with
// 77, which ctest's SKIP_RETURN_CODE reports as skipped rather than passed. Under CI (the CI
// variable set) a missing input is a failure instead: CI is where every input must be present.
#pragma once
#include <catch2/catch.hpp>

#include <cstdlib>

namespace fluidray_test {
// The exit status of a run that skipped something and failed nothing (the one code of every
// test script that can skip).
constexpr int skip_exit_code = 77;
// True in the sanitizer builds (ASan, TSan, the fuzz build; gcc and clang), where a case may
// use a smaller input of the same shape: the sanitizers check the code paths, not the size
// (docs/TESTING.md, "ASan + UBSan").
#if defined(__SANITIZE_ADDRESS__) || defined(__SANITIZE_THREAD__)
constexpr bool sanitized_build = true;
#elif defined(__has_feature)
#if __has_feature(address_sanitizer) || __has_feature(thread_sanitizer)
constexpr bool sanitized_build = true;
#else
constexpr bool sanitized_build = false;
#endif
#else
constexpr bool sanitized_build = false;
#endif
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
