// The one Catch2 main shared by all unit-test executables: Catch2's own, except that a run which
// failed nothing but skipped a case (FLUIDRAY_SKIP, skip.hpp) exits with 77 (ctest: skipped).
#define CATCH_CONFIG_RUNNER
#include "skip.hpp"

int main(int argc, char* argv[]) {
    const int failed = Catch::Session().run(argc, argv);
    if (failed == 0 && fluidray_test::skipped()) return fluidray_test::skip_exit_code;
    return failed;
}
