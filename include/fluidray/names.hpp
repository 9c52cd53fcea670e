// fluidray/names.hpp — the one string <-> enum table per enum of the C++ API: the names values
// have on command lines, in files, stats, messages and the steering protocol. Everyone parses
// and prints through these (name_of, parse_name, name_list, value_list).
#pragma once
#include "fluidray/frame.hpp"
#include "fluidray/insitu.hpp"
#include "fluidray/model.hpp"
#include "fluidray/render.hpp"
#include <cctype>
#include <cstddef>
#include <string>
#include <vector>

namespace fluidray {

template <class E> struct EnumName {
    E value;
    const char* name;
};

// A table: entries [0, names) give each value its name, in value order; entries after that
// are aliases accepted by parse_name only ("grayscale").
template <class E> struct EnumTable {
    const EnumName<E>* entries;
    std::size_t names;
    std::size_t size;
};

// The tables (lib/core/names.cpp), found by overload on a value of the enum.
EnumTable<RenderMode> enum_table(RenderMode);     // opaque, shadows, ao, transparent
EnumTable<Colormap> enum_table(Colormap);         // viridis, coolwarm, greyscale (grayscale)
EnumTable<Kind> enum_table(Kind);                 // inner, isolated, wall, free_surface
EnumTable<ScalingFit> enum_table(ScalingFit);     // polynomial, constant, lattice
EnumTable<Distribution> enum_table(Distribution); // auto, halo, gather
EnumTable<ScalarType> enum_table(ScalarType);     // float32, float64, int32, int64

// The name of a value; "unknown" for a value outside the table.
template <class E> const char* name_of(E value) noexcept {
    const EnumTable<E> t = enum_table(E{});
    for (std::size_t i = 0; i < t.names; ++i)
        if (t.entries[i].value == value) return t.entries[i].name;
    return "unknown";
}

// The value named `text` (any case, aliases included); false when there is none.
template <class E> bool parse_name(const std::string& text, E& out) {
    const EnumTable<E> t = enum_table(E{});
    for (std::size_t i = 0; i < t.size; ++i) {
        const std::string name = t.entries[i].name;
        bool same = name.size() == text.size();
        for (std::size_t c = 0; same && c < name.size(); ++c)
            same = std::tolower(static_cast<unsigned char>(text[c])) == name[c];
        if (same) {
            out = t.entries[i].value;
            return true;
        }
    }
    return false;
}

// The canonical names in value order (for CLI11's IsMember and protocol "choices").
template <class E> std::vector<std::string> names_of() {
    const EnumTable<E> t = enum_table(E{});
    std::vector<std::string> out;
    for (std::size_t i = 0; i < t.names; ++i)
        out.push_back(t.entries[i].name);
    return out;
}

// "opaque, shadows, ao or transparent", for messages.
template <class E> std::string name_list() {
    const std::vector<std::string> n = names_of<E>();
    std::string out;
    for (std::size_t i = 0; i < n.size(); ++i)
        out += (i == 0 ? "" : i + 1 == n.size() ? " or " : ", ") + n[i];
    return out;
}

// "0 opaque, 1 shadows, 2 ao, 3 transparent": the integer codes of the C ABI, for messages.
template <class E> std::string value_list() {
    const EnumTable<E> t = enum_table(E{});
    std::string out;
    for (std::size_t i = 0; i < t.names; ++i)
        out += (i == 0 ? "" : ", ") + std::to_string(static_cast<int>(t.entries[i].value)) + " " +
               t.entries[i].name;
    return out;
}

} // namespace fluidray
