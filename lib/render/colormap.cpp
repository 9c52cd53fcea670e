// render/colormap.cpp — the transfer function tables (17 samples of matplotlib's viridis and
// Moreland's coolwarm) and their interpolation.
#include "render/colormap.hpp"
#include <algorithm>
#include <cmath>

namespace fluidray {
namespace detail {
namespace {

constexpr int kSamples = 17;

const float kViridis[kSamples][3] = {
    {0.2670f, 0.0049f, 0.3294f}, {0.2823f, 0.0950f, 0.4173f}, {0.2788f, 0.1755f, 0.4834f},
    {0.2590f, 0.2515f, 0.5247f}, {0.2297f, 0.3224f, 0.5457f}, {0.1994f, 0.3876f, 0.5546f},
    {0.1727f, 0.4488f, 0.5579f}, {0.1490f, 0.5081f, 0.5573f}, {0.1276f, 0.5669f, 0.5506f},
    {0.1206f, 0.6258f, 0.5335f}, {0.1579f, 0.6838f, 0.5017f}, {0.2461f, 0.7389f, 0.4520f},
    {0.3692f, 0.7889f, 0.3829f}, {0.5160f, 0.8312f, 0.2943f}, {0.6785f, 0.8637f, 0.1895f},
    {0.8456f, 0.8873f, 0.0997f}, {0.9932f, 0.9062f, 0.1439f},
};

const float kCoolwarm[kSamples][3] = {
    {0.2298f, 0.2987f, 0.7537f}, {0.3042f, 0.4069f, 0.8453f}, {0.3837f, 0.5102f, 0.9178f},
    {0.4677f, 0.6056f, 0.9685f}, {0.5543f, 0.6901f, 0.9955f}, {0.6408f, 0.7608f, 0.9978f},
    {0.7240f, 0.8149f, 0.9757f}, {0.8006f, 0.8504f, 0.9300f}, {0.8674f, 0.8644f, 0.8626f},
    {0.9256f, 0.8255f, 0.7711f}, {0.9595f, 0.7670f, 0.6741f}, {0.9697f, 0.6905f, 0.5751f},
    {0.9567f, 0.5980f, 0.4773f}, {0.9214f, 0.4914f, 0.3834f}, {0.8654f, 0.3711f, 0.2958f},
    {0.7906f, 0.2314f, 0.2162f}, {0.7057f, 0.0156f, 0.1502f},
};

} // namespace

Eigen::Vector3f colormap(Colormap map, float value, float lo, float hi) {
    float x = 0.5f;
    if (hi != lo && std::isfinite(value)) x = (value - lo) / (hi - lo);
    if (!(x >= 0.0f)) x = 0.0f; // also catches NaN
    if (x > 1.0f) x = 1.0f;
    if (map == Colormap::Greyscale) return Eigen::Vector3f::Constant(0.1f + 0.85f * x);
    const float(*table)[3] = map == Colormap::Coolwarm ? kCoolwarm : kViridis;
    const float u = x * (kSamples - 1);
    const int i = std::min(static_cast<int>(u), kSamples - 2);
    const float w = u - static_cast<float>(i);
    return Eigen::Vector3f((1 - w) * table[i][0] + w * table[i + 1][0],
                           (1 - w) * table[i][1] + w * table[i + 1][1],
                           (1 - w) * table[i][2] + w * table[i + 1][2]);
}

} // namespace detail
} // namespace fluidray
