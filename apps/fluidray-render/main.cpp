// fluidray-render: renders a particle file offline (SPEC "Offline command line"), or compares
// two depth images (`fluidray-render compare ...`). Every failure is one line on stderr.
#include "fluidray/error.hpp"
#include "options.hpp"
#include <cstring>
#include <exception>
#include <iostream>
#include <new>

namespace {

int fail(const std::string& message, int status) {
    std::string m = message;
    for (char& c : m)
        if (c == '\n' || c == '\r') c = ' ';
    std::cerr << "fluidray-render: error: " << m << std::endl;
    return status;
}

} // namespace

int main(int argc, char** argv) {
    using namespace fluidray::cli;
    try {
        if (argc >= 2 && std::strcmp(argv[1], "compare") == 0)
            return compare_main(argc - 1, argv + 1);
        RenderJob job;
        if (!parse_render_args(argc, argv, job)) return 0;
        run(job);
        return 0;
    } catch (const UsageError& e) {
        return fail(std::string(e.what()) + " (see --help)", 2);
    } catch (const RunError& e) {
        return fail(e.what(), 1);
    } catch (const fluidray::Error& e) {
        return fail(e.what(), 1);
    } catch (const std::bad_alloc&) {
        return fail("out of memory", 1);
    } catch (const std::exception& e) {
        return fail(e.what(), 1);
    } catch (...) {
        return fail("unknown failure", 1);
    }
}
