// The string <-> enum tables of include/fluidray/names.hpp, one per enum.
#include "fluidray/names.hpp"

namespace fluidray {

namespace {

template <class E, std::size_t N>
EnumTable<E> table(const EnumName<E> (&entries)[N], std::size_t names) {
    return {entries, names, N};
}

const EnumName<RenderMode> render_modes[] = {{RenderMode::Opaque, "opaque"},
                                             {RenderMode::Shadows, "shadows"},
                                             {RenderMode::AO, "ao"},
                                             {RenderMode::Transparent, "transparent"}};
const EnumName<Colormap> colormaps[] = {{Colormap::Viridis, "viridis"},
                                        {Colormap::Coolwarm, "coolwarm"},
                                        {Colormap::Greyscale, "greyscale"},
                                        {Colormap::Greyscale, "grayscale"}};
const EnumName<Kind> kinds[] = {{Kind::Inner, "inner"},
                                {Kind::Isolated, "isolated"},
                                {Kind::Wall, "wall"},
                                {Kind::FreeSurface, "free_surface"}};
const EnumName<ScalingFit> scaling_fits[] = {{ScalingFit::Polynomial, "polynomial"},
                                             {ScalingFit::Constant, "constant"},
                                             {ScalingFit::Lattice, "lattice"}};
const EnumName<Distribution> distributions[] = {
    {Distribution::Auto, "auto"}, {Distribution::Halo, "halo"}, {Distribution::Gather, "gather"}};
const EnumName<ScalarType> scalar_types[] = {{ScalarType::Float32, "float32"},
                                             {ScalarType::Float64, "float64"},
                                             {ScalarType::Int32, "int32"},
                                             {ScalarType::Int64, "int64"}};

} // namespace

EnumTable<RenderMode> enum_table(RenderMode) {
    return table(render_modes, 4);
}
EnumTable<Colormap> enum_table(Colormap) {
    return table(colormaps, 3);
}
EnumTable<Kind> enum_table(Kind) {
    return table(kinds, 4);
}
EnumTable<ScalingFit> enum_table(ScalingFit) {
    return table(scaling_fits, 3);
}
EnumTable<Distribution> enum_table(Distribution) {
    return table(distributions, 3);
}
EnumTable<ScalarType> enum_table(ScalarType) {
    return table(scalar_types, 4);
}

} // namespace fluidray
