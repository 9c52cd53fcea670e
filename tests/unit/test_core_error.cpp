// Error messages stay one printable line, and validate() refuses smoothing lengths the float
// surface model cannot represent up front (instead of a late "G is singular" from the render).
#include "fluidray/error.hpp"
#include "fluidray/frame.hpp"
#include <catch2/catch.hpp>
#include <string>
#include <vector>

using namespace fluidray;

TEST_CASE("error: control bytes and NUL in a message are escaped, nothing is cut", "[core]") {
    const std::string raw = std::string("token '0.0") + '\0' + "5' and a\nnewline\x7f";
    const Error e(Stage::IO, raw);
    CHECK(e.message() == "token '0.0\\x005' and a\\x0anewline\\x7f");
    CHECK(std::string(e.what()) == "io: token '0.0\\x005' and a\\x0anewline\\x7f");
    // Escaping is idempotent: an error moved to another rank keeps its text.
    CHECK(e.on_rank(1).message() == e.message());
    const Error plain(Stage::Input, "h = 0.5 at index 3");
    CHECK(plain.message() == "h = 0.5 at index 3");
}

namespace {

// A frame of two particles with the given h, as an array or as constant_h.
struct TwoParticles {
    std::vector<double> x = {0, 0, 0, 1, 0, 0};
    std::vector<double> h;
    ParticleFrame frame(double value, bool as_array) {
        ParticleFrame f;
        f.count = 2;
        f.position = ArrayView::of(x.data(), 3);
        if (as_array) {
            h = {value, value};
            f.smoothing_length = ArrayView::of(h.data(), 1);
        } else {
            f.constant_h = value;
        }
        return f;
    }
};

} // namespace

TEST_CASE("validate: h outside 1e-12..1e12 is refused, the ends are accepted", "[core]") {
    for (const bool as_array : {true, false}) {
        INFO("as array: " << as_array);
        TwoParticles p;
        for (const double h : {1e-12, 1e-3, 1.0, 1e12})
            CHECK_NOTHROW(validate(p.frame(h, as_array)));
        for (const double h : {9.9e-13, 1e-15, 1e-30, 1.01e12, 1e20}) {
            INFO("h = " << h);
            try {
                validate(p.frame(h, as_array));
                FAIL("accepted");
            } catch (const Error& e) {
                CHECK(e.stage() == Stage::Input);
                CHECK(e.code() == ErrorCode::InvalidArgument);
                const std::string m = e.message();
                CHECK(m.find("outside 1e-12..1e12 length units") != std::string::npos);
                CHECK(m.find(as_array ? "index 0" : "constant h") != std::string::npos);
            }
        }
    }
}
