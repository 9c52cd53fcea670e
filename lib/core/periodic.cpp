// FrameWithoutImages: periodic images left out of a frame, arrays packed, rows remapped.
#include "core/periodic.hpp"
#include "fluidray/error.hpp"
#include <cstring>
#include <limits>

namespace fluidray {

namespace {

// Where an array that is present but has no elements points (never read).
const int64_t no_elements = 0;

// The first `owned` elements of `a`, then those at input indices `ghosts`, packed into `bytes`
// (same type and components); an absent array stays absent.
ArrayView pack(const ArrayView& a, std::size_t owned, const std::vector<uint32_t>& ghosts,
               std::vector<unsigned char>& bytes) {
    if (a.empty()) return a;
    const std::size_t element = scalar_size(a.type) * static_cast<std::size_t>(a.components);
    bytes.resize(element * (owned + ghosts.size()));
    const char* src = static_cast<const char*>(a.data);
    const std::ptrdiff_t stride = a.element_stride();
    if (owned > 0 && stride == static_cast<std::ptrdiff_t>(element))
        std::memcpy(bytes.data(), src, element * owned);
    else
        for (std::size_t i = 0; i < owned; ++i)
            std::memcpy(bytes.data() + i * element, src + static_cast<std::ptrdiff_t>(i) * stride,
                        element);
    for (std::size_t g = 0; g < ghosts.size(); ++g)
        std::memcpy(bytes.data() + (owned + g) * element,
                    src + static_cast<std::ptrdiff_t>(ghosts[g]) * stride, element);
    ArrayView out = a;
    out.data = bytes.empty() ? static_cast<const void*>(&no_elements) : bytes.data();
    out.stride = 0;
    return out;
}

// Ghost arrays (element 0 = the first ghost) of the kept ghosts.
ArrayView pack_ghost_array(const ArrayView& a, std::size_t count,
                           const std::vector<uint32_t>& ghosts, std::vector<unsigned char>& bytes) {
    std::vector<uint32_t> local(ghosts.size());
    for (std::size_t g = 0; g < ghosts.size(); ++g)
        local[g] = static_cast<uint32_t>(ghosts[g] - count);
    return pack(a, 0, local, bytes);
}

// The owned rows without entries to dropped particles (to[j] < 0), indices renumbered: the
// kept entries counted row by row, then copied, both in parallel (rows are independent).
template <class Index>
void remap_rows(const ParticleFrame& f, const std::vector<int32_t>& to,
                std::vector<int64_t>& offsets, std::vector<int32_t>& indices) {
    const char* data = static_cast<const char*>(f.neighbour_indices.data);
    const std::ptrdiff_t stride = f.neighbour_indices.element_stride();
    auto entry = [&](int64_t k) {
        return to[static_cast<std::size_t>(*reinterpret_cast<const Index*>(data + k * stride))];
    };
    const auto rows = static_cast<int64_t>(f.count);
    offsets.assign(f.count + 1, 0);
#pragma omp parallel for schedule(dynamic, 1024)
    for (int64_t i = 0; i < rows; ++i) {
        int64_t kept = 0;
        const auto r = static_cast<std::size_t>(i);
        for (int64_t k = f.neighbour_offsets.get_int(r); k < f.neighbour_offsets.get_int(r + 1);
             ++k)
            kept += entry(k) >= 0;
        offsets[r + 1] = kept;
    }
    for (std::size_t i = 0; i < f.count; ++i)
        offsets[i + 1] += offsets[i];
    indices.resize(static_cast<std::size_t>(offsets[f.count]));
#pragma omp parallel for schedule(dynamic, 1024)
    for (int64_t i = 0; i < rows; ++i) {
        const auto r = static_cast<std::size_t>(i);
        auto out = static_cast<std::size_t>(offsets[r]);
        for (int64_t k = f.neighbour_offsets.get_int(r); k < f.neighbour_offsets.get_int(r + 1);
             ++k)
            if (const int32_t j = entry(k); j >= 0) indices[out++] = j;
    }
}

} // namespace

FrameWithoutImages::FrameWithoutImages(const ParticleFrame& f, const std::string& attribute,
                                       bool every_ghost_an_image)
    : frame_(f) {
    if (f.ghost_count == 0 || (f.ghost_periodic.empty() && !every_ghost_an_image)) return;
    if (!every_ghost_an_image)
        for (std::size_t g = 0; g < f.ghost_count; ++g)
            if (f.ghost_periodic.get_int(g) == 0)
                kept_.push_back(static_cast<uint32_t>(f.count + g));
    dropped_ = f.ghost_count - kept_.size();
    frame_.ghost_periodic = {};
    if (dropped_ == 0) {
        kept_.clear();
        return;
    }
    if (f.total() > static_cast<std::size_t>(std::numeric_limits<int32_t>::max()))
        throw Error(Stage::Input, "a frame with periodic images holds at most 2^31 - 1 "
                                  "particles per rank");

    frame_.ghost_count = kept_.size();
    frame_.position = pack(f.position, f.count, kept_, position_);
    frame_.velocity = pack(f.velocity, f.count, kept_, velocity_);
    frame_.smoothing_length = pack(f.smoothing_length, f.count, kept_, h_);
    frame_.kind = pack(f.kind, f.count, kept_, kind_);
    frame_.attributes.clear();
    if (!attribute.empty())
        if (const NamedArray* a = f.find_attribute(attribute))
            frame_.attributes.push_back({a->name, pack(a->view, f.count, kept_, attribute_)});
    frame_.ghost_owner = pack_ghost_array(f.ghost_owner, f.count, kept_, owner_);
    frame_.ghost_owner_index = pack_ghost_array(f.ghost_owner_index, f.count, kept_, owner_index_);
    frame_.particle_id = pack(f.particle_id, f.count, kept_, id_);

    if (f.neighbour_offsets.empty() || f.neighbour_indices.empty()) return;
    std::vector<int32_t> to(f.total(), -1);
    for (std::size_t i = 0; i < f.count; ++i)
        to[i] = static_cast<int32_t>(i);
    for (std::size_t g = 0; g < kept_.size(); ++g)
        to[kept_[g]] = static_cast<int32_t>(f.count + g);
    if (f.neighbour_indices.type == ScalarType::Int64)
        remap_rows<int64_t>(f, to, offsets_, indices_);
    else
        remap_rows<int32_t>(f, to, offsets_, indices_);
    frame_.neighbour_offsets = ArrayView::of(offsets_.data());
    frame_.neighbour_indices = indices_.empty() ? ArrayView{&no_elements, ScalarType::Int32, 0, 1}
                                                : ArrayView::of(indices_.data());
}

} // namespace fluidray
