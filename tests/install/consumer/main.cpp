// Consumer of the installed C++ API: preprocess a small lattice block and check the model.
#include <cstdio>
#include <fluidray/preprocess.hpp>
#include <vector>

int main() {
    std::vector<double> pos;
    const double h = 1.0, dx = 0.4 * h;
    for (int z = 0; z < 8; ++z)
        for (int y = 0; y < 8; ++y)
            for (int x = 0; x < 8; ++x) {
                pos.push_back(x * dx);
                pos.push_back(y * dx);
                pos.push_back(z * dx);
            }
    fluidray::ParticleFrame frame;
    frame.count = pos.size() / 3;
    frame.position = fluidray::ArrayView::of(pos.data(), 3);
    frame.constant_h = h;
    const fluidray::SurfaceModel model = fluidray::preprocess(frame);
    std::printf("particles %zu thick %zu inner %zu\n", model.stats.particles, model.thick_count(),
                model.inner_count());
    return model.stats.particles == frame.count && model.thick_count() > 0 ? 0 : 1;
}
