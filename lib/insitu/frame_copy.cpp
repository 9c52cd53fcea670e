// FrameCopy: strided solver arrays packed into vectors of the same element type.
#include "insitu/frame_copy.hpp"
#include <cstring>

namespace fluidray {

namespace {

// Packs n elements of `a` into `bytes`; returns the packed view (absent stays absent).
ArrayView pack(const ArrayView& a, std::size_t n, std::vector<unsigned char>& bytes) {
    if (a.empty()) return a;
    const std::size_t element = scalar_size(a.type) * static_cast<std::size_t>(a.components);
    bytes.resize(element * n);
    const char* src = static_cast<const char*>(a.data);
    const std::ptrdiff_t stride = a.element_stride();
    if (n > 0 && stride == static_cast<std::ptrdiff_t>(element))
        std::memcpy(bytes.data(), src, element * n);
    else
        for (std::size_t i = 0; i < n; ++i)
            std::memcpy(bytes.data() + i * element, src + static_cast<std::ptrdiff_t>(i) * stride,
                        element);
    ArrayView out = a;
    // An empty vector may have no storage: keep the array "present" with a valid pointer.
    out.data = bytes.empty() ? static_cast<const void*>(&a) : bytes.data();
    out.stride = 0;
    return out;
}

} // namespace

FrameCopy::FrameCopy(const ParticleFrame& s, const std::string& color_by, bool all_attributes) {
    const std::size_t n = s.total();
    frame.count = s.count;
    frame.ghost_count = s.ghost_count;
    frame.constant_h = s.constant_h;
    frame.position = pack(s.position, n, position_);
    frame.velocity = pack(s.velocity, n, velocity_);
    frame.smoothing_length = pack(s.smoothing_length, n, h_);
    frame.kind = pack(s.kind, n, kind_);
    const NamedArray* wanted = color_by.empty() ? nullptr : s.find_attribute(color_by);
    attributes_.reserve(s.attributes.size()); // the views point into these vectors
    for (const NamedArray& a : s.attributes)
        if (all_attributes || &a == wanted) {
            attributes_.emplace_back();
            frame.attributes.push_back({a.name, pack(a.view, n, attributes_.back())});
        }
    if (!s.neighbour_offsets.empty() && !s.neighbour_indices.empty()) {
        const int64_t first = s.neighbour_offsets.get_int(0);
        offsets_.resize(s.count + 1);
        for (std::size_t i = 0; i <= s.count; ++i)
            offsets_[i] = s.neighbour_offsets.get_int(i) - first;
        indices_.resize(static_cast<std::size_t>(offsets_[s.count]));
        for (std::size_t k = 0; k < indices_.size(); ++k)
            indices_[k] = s.neighbour_indices.get_int(static_cast<std::size_t>(first) + k);
        frame.neighbour_offsets = {offsets_.data(), ScalarType::Int64, 0, 1};
        frame.neighbour_indices = {indices_.empty() ? static_cast<const void*>(offsets_.data())
                                                    : indices_.data(),
                                   ScalarType::Int64, 0, 1};
        frame.neighbour_half = s.neighbour_half;
        frame.neighbour_self = s.neighbour_self;
        frame.neighbour_radius_h = s.neighbour_radius_h;
    }
    frame.ghost_owner = pack(s.ghost_owner, s.ghost_count, ghost_owner_);
    frame.ghost_owner_index = pack(s.ghost_owner_index, s.ghost_count, ghost_owner_index_);
    frame.ghost_periodic = pack(s.ghost_periodic, s.ghost_count, ghost_periodic_);
    frame.ghost_width = s.ghost_width;
    frame.particle_id = pack(s.particle_id, n, particle_id_);
    bytes = particle_id_.size() + position_.size() + velocity_.size() + h_.size() + kind_.size() +
            ghost_owner_.size() + ghost_owner_index_.size() + ghost_periodic_.size() +
            sizeof(int64_t) * (offsets_.size() + indices_.size());
    for (const auto& a : attributes_) bytes += a.size();
}

} // namespace fluidray
