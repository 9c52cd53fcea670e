// Seeded, bounded fuzz of fluidray_execute through the public header (issue 13): the particles
// of one valid frame in other layouts must give its image byte for byte; frames breaking one
// rule each must be refused with a message naming the field; and the valid frame must render
// the same image right after every failure (no state is corrupted).
#include "abi_test.hpp"
#include "fluidray/fluidray.h"
#include "particles.h"
#include <catch2/catch.hpp>
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <functional>
#include <limits>
#include <random>
#include <string>
#include <vector>

using abi_test::Context;
using abi_test::Image;

namespace {

const uint64_t kSeed = 20261215;     // printed with every failure
const int kMaxCases = 1500;          // bounded by count
const double kBudgetSeconds = 40.0;  // and by time (the loop stops; nothing is asserted on it)
const double kNaN = std::numeric_limits<double>::quiet_NaN();
const double kInf = std::numeric_limits<double>::infinity();
#ifdef FLUIDRAY_TEST_STUB
const bool kImages = false; // the stub checks and records, it renders nothing
#else
const bool kImages = true;
#endif

// The reference particles as plain values (floats, so every layout holds them exactly).
struct Data {
    int64_t n = 0;
    std::vector<double> x, v, h, kind, pressure; // n * 3, n * 3, n, n, n
    std::vector<double> offsets, indices;        // complete rows within 1.25 h_i, ascending
    std::vector<test_particle> p;                // the same as the C tests' particle structs
};

Data reference_data() {
    // 8 x 6 x 6 at h = 0.25 minus the wavy top: fewer than 256 rows, so the neighbour-row
    // check looks at every row and a broken one is always found.
    Data d;
    std::vector<test_particle>& p = d.p;
    p.resize(8 * 6 * 6);
    d.n = test_block(p.data(), 8, 6, 6, 0.25);
    p.resize(static_cast<std::size_t>(d.n));
    for (int64_t i = 0; i < d.n; ++i) {
        for (int c = 0; c < 3; ++c) {
            d.x.push_back(p[i].x[c]);
            d.v.push_back(p[i].v[c]);
        }
        d.h.push_back(p[i].h);
        d.kind.push_back(p[i].kind);
        d.pressure.push_back(p[i].pressure);
    }
    d.offsets.push_back(0);
    for (int64_t i = 0; i < d.n; ++i) {
        for (int64_t j = 0; j < d.n; ++j) {
            double d2 = 0.0;
            for (int c = 0; c < 3; ++c)
                d2 += (d.x[3 * j + c] - d.x[3 * i + c]) * (d.x[3 * j + c] - d.x[3 * i + c]);
            if (d2 <= (1.25 * d.h[i]) * (1.25 * d.h[i])) d.indices.push_back(double(j));
        }
        d.offsets.push_back(double(d.indices.size()));
    }
    return d;
}

std::size_t scalar_bytes(int32_t type) {
    return type == FLUIDRAY_TYPE_FLOAT64 || type == FLUIDRAY_TYPE_INT64 ? 8 : 4;
}

void store(char* p, int32_t type, double value) {
    switch (type) {
    case FLUIDRAY_TYPE_FLOAT32: {
        const float f = static_cast<float>(value);
        std::memcpy(p, &f, 4);
        break;
    }
    case FLUIDRAY_TYPE_FLOAT64:
        std::memcpy(p, &value, 8);
        break;
    case FLUIDRAY_TYPE_INT32: {
        const int32_t i = static_cast<int32_t>(value);
        std::memcpy(p, &i, 4);
        break;
    }
    default: {
        const int64_t i = static_cast<int64_t>(value);
        std::memcpy(p, &i, 8);
        break;
    }
    }
}

// One array of a frame in some layout: where its values live and how they are described.
struct Field {
    std::string name;          // as the messages name it: "frame->position"
    fluidray_array* slot;      // in the frame or in an attribute
    const std::vector<double>* values;
    int64_t count;             // elements
    int components;            // per element
    bool floats;               // float32/float64 (else int32/int64); attributes: either
    char* data = nullptr;      // first element (mutable copy)
    int64_t stride = 0;        // bytes between elements
};

// A frame holding the reference data in a layout drawn from rng: element types, interleaved
// records or separate arrays, padded strides, default or explicit components, constant h or an
// array, the colour attribute's name in another case, extra attributes before or after it.
class Layout {
  public:
    Layout(const Data& d, bool rows, std::mt19937_64* rng) {
        fluidray_frame_init(&frame);
        frame.owned_count = d.n;
        frame.time = 1.5;
        frame.step = 3;
        auto coin = [&] { return rng != nullptr && ((*rng)() & 1) != 0; };
        auto pick = [&](int k) { return rng != nullptr ? static_cast<int>((*rng)() % k) : 0; };
        auto float_type = [&] {
            return rng == nullptr ? FLUIDRAY_TYPE_FLOAT32
                                  : (coin() ? FLUIDRAY_TYPE_FLOAT64 : FLUIDRAY_TYPE_FLOAT32);
        };
        auto int_type = [&] { return coin() ? FLUIDRAY_TYPE_INT64 : FLUIDRAY_TYPE_INT32; };

        // Attributes: the coloured one and up to two others (arbitrary types and values,
        // NaN included: nobody colours by them).
        const int extra = pick(3);
        const int coloured_at = pick(extra + 1);
        static const char* const spellings[] = {"pressure", "Pressure", "PRESSURE"};
        for (int k = 0; k <= extra; ++k) {
            if (k == coloured_at) {
                names_.push_back(spellings[pick(3)]);
            } else {
                names_.push_back("unused" + std::to_string(k));
                junk_.emplace_back(static_cast<std::size_t>(d.n) * 4);
                for (double& value : junk_.back())
                    value = pick(7) == 0 ? kNaN : double(pick(1000)) - 500.0;
            }
        }
        attributes.resize(names_.size());
        std::size_t junk_k = 0;
        fields.reserve(16);
        auto add = [&](const std::string& name, fluidray_array* slot,
                       const std::vector<double>* values, int64_t count, int comps, bool floats,
                       int32_t type) {
            Field f{name, slot, values, count, comps, floats};
            slot->type = type;
            slot->components = (comps == 3 || comps == 1) && coin() ? 0 : comps;
            fields.push_back(f);
        };
        add("frame->position", &frame.position, &d.x, d.n, 3, true, float_type());
        add("frame->velocity", &frame.velocity, &d.v, d.n, 3, true, float_type());
        if (!coin() || rng == nullptr)
            add("frame->smoothing_length", &frame.smoothing_length, &d.h, d.n, 1, true,
                float_type());
        else
            frame.constant_h = d.h[0]; // the block has one h
        add("frame->kind", &frame.kind, &d.kind, d.n, 1, false,
            rng == nullptr ? FLUIDRAY_TYPE_INT32 : int_type());
        for (std::size_t k = 0; k < names_.size(); ++k) {
            attributes[k].name = names_[k].c_str();
            const std::string slot = "frame->attributes[" + std::to_string(k) + "]";
            if (static_cast<int>(k) == coloured_at) {
                add(slot, &attributes[k].array, &d.pressure, d.n, 1, true, float_type());
                coloured = static_cast<int>(k);
            } else {
                const int comps = 1 + pick(4);
                add(slot, &attributes[k].array, &junk_[junk_k++], d.n, comps, true,
                    static_cast<int32_t>(pick(2)));
                fields.back().floats = true;
            }
        }
        frame.attributes = attributes.data();
        frame.attribute_count = static_cast<int64_t>(attributes.size());
        if (rows) {
            add("frame->neighbour_offsets", &frame.neighbour_offsets, &d.offsets, d.n + 1, 1,
                false, int_type());
            add("frame->neighbour_indices", &frame.neighbour_indices, &d.indices,
                static_cast<int64_t>(d.indices.size()), 1, false, int_type());
        }
        // Storage: fields of one group share interleaved records; padding in scalars.
        const int groups = 1 + pick(3);
        std::vector<int> group(fields.size());
        for (std::size_t k = 0; k < fields.size(); ++k)
            group[k] = fields[k].count == d.n ? pick(groups) : groups + static_cast<int>(k);
        for (std::size_t k = 0; k < fields.size(); ++k) {
            if (fields[k].data != nullptr) continue;
            std::vector<std::size_t> members;
            for (std::size_t m = k; m < fields.size(); ++m)
                if (group[m] == group[k]) members.push_back(m);
            std::vector<int64_t> at(members.size());
            int64_t record = 0;
            for (std::size_t m = 0; m < members.size(); ++m) {
                const Field& f = fields[members[m]];
                const auto s = static_cast<int64_t>(scalar_bytes(f.slot->type));
                record = (record + s - 1) / s * s + s * pick(3);
                at[m] = record;
                record += s * f.components;
            }
            record = (record + 7) / 8 * 8 + 8 * pick(2);
            const int64_t count = fields[k].count;
            buffers_.emplace_back(static_cast<std::size_t>((record * count + 7) / 8 + 1));
            char* base = reinterpret_cast<char*>(buffers_.back().data());
            for (std::size_t m = 0; m < members.size(); ++m) {
                Field& f = fields[members[m]];
                f.data = base + at[m];
                const auto s = static_cast<int64_t>(scalar_bytes(f.slot->type));
                const bool packed = members.size() == 1 && at[m] == 0 &&
                                    record == s * f.components && coin();
                f.stride = record;
                f.slot->data = f.data;
                f.slot->stride = packed ? 0 : record;
                for (int64_t i = 0; i < f.count; ++i)
                    for (int c = 0; c < f.components; ++c)
                        store(f.data + i * record + c * s, f.slot->type,
                              (*f.values)[static_cast<std::size_t>(i * f.components + c)]);
            }
        }
    }
    Layout(const Layout&) = delete;
    Layout& operator=(const Layout&) = delete;

    // Writes value into element i, component c of field f (in its own type).
    void poke(const Field& f, int64_t i, int c, double value) {
        store(f.data + i * f.stride + c * static_cast<int64_t>(scalar_bytes(f.slot->type)),
              f.slot->type, value);
    }
    Field* find(const std::string& name) {
        for (Field& f : fields)
            if (f.name == name) return &f;
        return nullptr;
    }

    fluidray_frame frame;
    std::vector<fluidray_attribute> attributes;
    std::vector<Field> fields;
    int coloured = -1;

  private:
    std::vector<std::string> names_;
    std::vector<std::vector<double>> junk_;
    std::vector<std::vector<uint64_t>> buffers_; // 8-byte aligned storage
};

// One rule-breaking change of a valid layout; returns the fragments the message must hold
// ('|' between two), or "" when the change does not apply to this layout (the case is skipped).
using Mutation = std::function<std::string(Layout&, std::mt19937_64&, const Data&)>;

struct NamedMutation {
    const char* what;
    Mutation apply;
    int rows = -1; // 1: needs neighbour rows, 0: needs a frame without, -1: either
};

Field* any_field(Layout& l, std::mt19937_64& rng) {
    return &l.fields[rng() % l.fields.size()];
}

std::vector<NamedMutation> mutations() {
    std::vector<NamedMutation> m;
    m.push_back({"type not a fluidray_type", [](Layout& l, std::mt19937_64& rng, const Data&) {
                     static const int32_t bad[] = {-1, 4, 99, std::numeric_limits<int32_t>::min(),
                                                   std::numeric_limits<int32_t>::max()};
                     Field* f = any_field(l, rng);
                     f->slot->type = bad[rng() % 5];
                     return f->name;
                 }});
    m.push_back({"integer type for a float array or the reverse",
                 [](Layout& l, std::mt19937_64& rng, const Data&) {
                     Field* f = any_field(l, rng);
                     while (f->name.find("attributes") != std::string::npos)
                         f = any_field(l, rng); // any type is fine for attributes
                     f->slot->type = f->floats ? FLUIDRAY_TYPE_INT32 + int32_t(rng() % 2)
                                               : FLUIDRAY_TYPE_FLOAT32 + int32_t(rng() % 2);
                     return f->name;
                 }});
    m.push_back({"wrong components", [](Layout& l, std::mt19937_64& rng, const Data&) {
                     Field* f = any_field(l, rng);
                     const bool attribute = f->name.find("attributes") != std::string::npos;
                     static const int32_t vec_bad[] = {1, 2, 4, -1, 7};
                     static const int32_t one_bad[] = {2, 3, -1, 1000};
                     static const int32_t attr_bad[] = {5, -1, 100};
                     f->slot->components = attribute         ? attr_bad[rng() % 3]
                                           : f->components == 3 ? vec_bad[rng() % 5]
                                                                : one_bad[rng() % 4];
                     return f->name;
                 }});
    m.push_back({"stride smaller than an element",
                 [](Layout& l, std::mt19937_64& rng, const Data&) {
                     Field* f = any_field(l, rng);
                     const int comps = f->slot->components == 0 ? f->components
                                                                : f->slot->components;
                     const auto element = int64_t(scalar_bytes(f->slot->type)) * comps;
                     f->slot->stride = rng() % 2 ? -element : 1 + int64_t(rng() % (element - 1));
                     return f->name;
                 }});
    m.push_back({"stride not a multiple of the scalar", [](Layout& l, std::mt19937_64& rng,
                                                           const Data&) {
                     Field* f = any_field(l, rng);
                     f->slot->stride = f->stride + 1 + int64_t(rng() % 3);
                     return f->name;
                 }});
    m.push_back({"misaligned data", [](Layout& l, std::mt19937_64& rng, const Data&) {
                     Field* f = any_field(l, rng);
                     f->slot->data = f->data + 1 + rng() % 3;
                     return f->name;
                 }});
    m.push_back({"NULL data with a count", [](Layout& l, std::mt19937_64& rng, const Data&) {
                     Field* f = any_field(l, rng);
                     // Velocity and kind may be absent (a valid frame of another image).
                     while (f->name == "frame->velocity" || f->name == "frame->kind")
                         f = any_field(l, rng);
                     f->slot->data = nullptr;
                     // One list without the other: the message names the pair.
                     if (f->name.find("neighbour") != std::string::npos)
                         return std::string("frame->neighbour_");
                     return f->name;
                 }});
    m.push_back({"negative count", [](Layout& l, std::mt19937_64& rng, const Data&) {
                     const int64_t value = -1 - int64_t(rng() % 1000);
                     switch (rng() % 3) {
                     case 0:
                         l.frame.owned_count = value;
                         return std::string("frame->owned_count");
                     case 1:
                         l.frame.ghost_count = value;
                         return std::string("frame->ghost_count");
                     default:
                         l.frame.attribute_count = value;
                         return std::string("frame->attribute_count");
                     }
                 }});
    m.push_back({"counts too large to be real", [](Layout& l, std::mt19937_64& rng, const Data&) {
                     if (rng() % 2) {
                         l.frame.owned_count = int64_t(1) << (31 + rng() % 30);
                         return std::string("frame->owned_count");
                     }
                     l.frame.attribute_count = 1025 + int64_t(rng() % 100000);
                     return std::string("frame->attribute_count");
                 }});
    m.push_back({"attributes NULL with a count", [](Layout& l, std::mt19937_64&, const Data&) {
                     l.frame.attributes = nullptr;
                     return std::string("frame->attributes");
                 }});
    m.push_back({"NaN or Inf position or velocity", [](Layout& l, std::mt19937_64& rng,
                                                       const Data& d) {
                     Field* f = l.find(rng() % 2 ? "frame->position" : "frame->velocity");
                     const int64_t i = int64_t(rng() % uint64_t(d.n));
                     const double bad[] = {kNaN, kInf, -kInf};
                     l.poke(*f, i, int(rng() % 3), bad[rng() % 3]);
                     return f->name + " has a non-finite value at index " + std::to_string(i);
                 }});
    m.push_back({"h <= 0 or not finite", [](Layout& l, std::mt19937_64& rng, const Data& d) {
                     const double bad[] = {0.0, -0.25, -kInf, kNaN, kInf};
                     const double value = bad[rng() % 5];
                     Field* f = l.find("frame->smoothing_length");
                     if (f == nullptr) {
                         l.frame.constant_h = value;
                         return std::string("frame->constant_h");
                     }
                     l.poke(*f, int64_t(rng() % uint64_t(d.n)), 0, value);
                     return f->name;
                 }});
    m.push_back({"kind code outside 0..3", [](Layout& l, std::mt19937_64& rng, const Data& d) {
                     Field* f = l.find("frame->kind");
                     const double bad[] = {-1.0, 4.0, 17.0, -2147483648.0, 2147483647.0};
                     const int64_t i = int64_t(rng() % uint64_t(d.n));
                     l.poke(*f, i, 0, bad[rng() % 5]);
                     return f->name;
                 }});
    m.push_back({"non-finite time or solver_step_s", [](Layout& l, std::mt19937_64& rng,
                                                        const Data&) {
                     const double bad[] = {kNaN, kInf, -kInf};
                     if (rng() % 2) {
                         l.frame.time = bad[rng() % 3];
                         return std::string("frame->time");
                     }
                     l.frame.solver_step_s = kNaN;
                     return std::string("frame->solver_step_s");
                 }});
    m.push_back({"colour-mapped value not finite or beyond float range",
                 [](Layout& l, std::mt19937_64& rng, const Data& d) {
                     Field* f = l.find("frame->attributes[" + std::to_string(l.coloured) + "]");
                     const int64_t i = int64_t(rng() % uint64_t(d.n));
                     const double bad[] = {kNaN, kInf, -kInf, 1e300, -1e39};
                     l.poke(*f, i, 0, bad[rng() % 5]);
                     return "(colour mapped) has a|at index " + std::to_string(i) + " ";
                 }});
    m.push_back({"attribute name NULL or empty", [](Layout& l, std::mt19937_64& rng, const Data&) {
                     const std::size_t k = rng() % l.attributes.size();
                     l.attributes[k].name = rng() % 2 ? nullptr : "";
                     return "frame->attributes[" + std::to_string(k) + "]";
                 }});
    m.push_back({"colour attribute missing", [](Layout& l, std::mt19937_64&, const Data&) {
                     l.attributes[static_cast<std::size_t>(l.coloured)].name = "temperature";
                     return std::string("'pressure'");
                 }});
    m.push_back({"neighbour lists half given", [](Layout& l, std::mt19937_64& rng, const Data&) {
                     if (l.frame.neighbour_offsets.data == nullptr) return std::string();
                     if (rng() % 2)
                         l.frame.neighbour_offsets.data = nullptr;
                     else
                         l.frame.neighbour_indices.data = nullptr;
                     return std::string("frame->neighbour_");
                 },
                 1});
    m.push_back({"neighbour offsets not from 0 or decreasing", [](Layout& l, std::mt19937_64& rng,
                                                                  const Data& d) {
                     Field* f = l.find("frame->neighbour_offsets");
                     if (f == nullptr) return std::string();
                     if (rng() % 2) {
                         l.poke(*f, 0, 0, 1.0 + double(rng() % 5));
                     } else {
                         const int64_t i = 1 + int64_t(rng() % uint64_t(d.n - 1));
                         l.poke(*f, i, 0, d.offsets[size_t(i - 1)] - 1.0);
                     }
                     return f->name;
                 },
                 1});
    m.push_back({"neighbour index out of range", [](Layout& l, std::mt19937_64& rng,
                                                    const Data& d) {
                     Field* f = l.find("frame->neighbour_indices");
                     if (f == nullptr) return std::string();
                     const double bad[] = {-1.0, double(d.n), double(d.n) + 1000.0, 2147483647.0};
                     l.poke(*f, int64_t(rng() % d.indices.size()), 0, bad[rng() % 4]);
                     return f->name;
                 },
                 1});
    m.push_back({"neighbour row repeats or misses an index", [](Layout& l, std::mt19937_64& rng,
                                                                const Data& d) {
                     Field* f = l.find("frame->neighbour_indices");
                     if (f == nullptr) return std::string();
                     // Entry k of a row of at least two takes the value of entry k + 1 (a
                     // repeat, and the old value is missing).
                     for (;;) {
                         const auto i = std::size_t(rng() % uint64_t(d.n));
                         const auto b = std::size_t(d.offsets[i]);
                         const auto e = std::size_t(d.offsets[i + 1]);
                         if (e - b < 2) continue;
                         const std::size_t k = b + std::size_t(rng() % (e - b - 1));
                         l.poke(*f, int64_t(k), 0, d.indices[k + 1]);
                         return f->name;
                     }
                 },
                 1});
    m.push_back({"a ghost at an owned particle's position", [](Layout& l, std::mt19937_64& rng,
                                                               const Data& d) {
                     if (l.frame.neighbour_offsets.data != nullptr) return std::string();
                     // The last particle becomes a ghost sitting on an owned one.
                     const int64_t twin = int64_t(rng() % uint64_t(d.n - 1));
                     Field* f = l.find("frame->position");
                     for (int c = 0; c < 3; ++c)
                         l.poke(*f, d.n - 1, c, d.x[std::size_t(3 * twin + c)]);
                     l.frame.owned_count = d.n - 1;
                     l.frame.ghost_count = 1;
                     return f->name;
                 },
                 0});
    return m;
}

} // namespace

TEST_CASE("frame fuzz: layouts, rule-breaking frames and recovery", "[abi][fuzz]") {
    const Data d = reference_data();
    REQUIRE(d.n < 256);
    const auto started = std::chrono::steady_clock::now();
    Context ctx(64, 48, "pressure");
    int callback_calls = 0;
    std::string callback_message;
    std::pair<int*, std::string*> sink{&callback_calls, &callback_message};
    REQUIRE(fluidray_set_error_callback(
                ctx.get(),
                [](void* user, fluidray_status, const char* message) {
                    auto* self = static_cast<std::pair<int*, std::string*>*>(user);
                    ++*self->first;
                    *self->second = message;
                },
                &sink) == FLUIDRAY_SUCCESS);

    // The references: the canonical layout, without and with neighbour rows, each on a fresh
    // context, then again on the fuzzed one. The stub renders nothing: there, valid frames
    // must succeed and broken ones fail exactly as in the real library.
    Layout plain(d, false, nullptr), with_rows(d, true, nullptr);
    Image reference[2];
    if (kImages) {
        Context fresh(64, 48, "pressure");
        reference[0] = fresh.render(plain.frame);
        reference[1] = fresh.render(with_rows.frame);
        REQUIRE(reference[0].covered() > 300); // measured 1044 of 3072
    }
    // A valid frame succeeds and (with images) gives the reference image byte for byte.
    auto renders = [&](const fluidray_frame& frame, bool rows) {
        const fluidray_status s = ctx.execute(frame);
        return s == FLUIDRAY_SUCCESS && (!kImages || ctx.image() == reference[rows]);
    };
    REQUIRE(renders(plain.frame, false));
    // The C tests' array of particle structs (float positions, double h) is one more layout.
    fluidray_attribute pressure;
    fluidray_frame structs;
    test_frame(&structs, d.p.data(), d.n, &pressure, 1);
    REQUIRE(renders(structs, false));

    const std::vector<NamedMutation> rules = mutations();
    int cases = 0, layouts = 0, refusals = 0, failures = 0;
    std::vector<int> applied(rules.size(), 0);
    for (; cases < kMaxCases && failures < 5; ++cases) {
        const double elapsed =
            std::chrono::duration<double>(std::chrono::steady_clock::now() - started).count();
        if (elapsed > kBudgetSeconds) break;
        const uint64_t seed = kSeed + static_cast<uint64_t>(cases);
        std::mt19937_64 rng(seed);
        // Every fourth case is a valid layout; the others cycle through the rules.
        const bool valid = cases % 4 == 0;
        const std::size_t rule =
            static_cast<std::size_t>(cases / 4 * 3 + cases % 4 - 1) % rules.size();
        const bool rows = valid ? (cases / 4) % 2 != 0
                                : rules[rule].rows >= 0 ? rules[rule].rows != 0 : rng() % 2 != 0;
        Layout layout(d, rows, &rng);
        if (valid) {
            ++layouts;
            const bool same = renders(layout.frame, rows);
            INFO("seed " << seed << " (valid layout, rows " << rows << "): " << ctx.error());
            CHECK(same);
            failures += !same;
            continue;
        }
        const std::string field = rules[rule].apply(layout, rng, d);
        REQUIRE_FALSE(field.empty()); // every rule applies to the rows it asks for
        ++applied[rule];
        ++refusals;
        const int calls_before = callback_calls;
        const fluidray_status s = ctx.execute(layout.frame);
        const std::string message = ctx.error();
        INFO("seed " << seed << ": " << rules[rule].what << " (rows " << rows << "), expected '"
                     << field << "' in: " << message);
        bool named = true;
        for (std::size_t at = 0; at <= field.size();) {
            const std::size_t bar = std::min(field.find('|', at), field.size());
            named = named && message.find(field.substr(at, bar - at)) != std::string::npos;
            at = bar + 1;
        }
        const bool refused = s == FLUIDRAY_ERROR_INVALID_ARGUMENT && named &&
                             message.find("fluidray_execute") != std::string::npos &&
                             callback_calls == calls_before + 1 && callback_message == message;
        CHECK(s == FLUIDRAY_ERROR_INVALID_ARGUMENT);
        CHECK(named);
        CHECK(message.find("fluidray_execute") != std::string::npos);
        CHECK(callback_calls == calls_before + 1);
        CHECK(callback_message == message);
        // fluidray_get_info says the last frame failed.
        fluidray_info info;
        REQUIRE(fluidray_get_info(ctx.get(), &info) == FLUIDRAY_SUCCESS);
        const bool told = info.last_status == FLUIDRAY_ERROR_INVALID_ARGUMENT &&
                          info.frames_failed == refusals;
        CHECK(told);
        // The failure left nothing behind: the valid frame renders the same image.
        const bool recovered = renders(rows ? with_rows.frame : plain.frame, rows);
        CHECK(recovered);
        REQUIRE(fluidray_get_info(ctx.get(), &info) == FLUIDRAY_SUCCESS);
        CHECK(info.last_status == FLUIDRAY_SUCCESS);
        failures += !refused || !told || !recovered;
    }
    std::printf("frame fuzz: seed %llu, %d cases (%d valid layouts, %d rule-breaking frames) "
                "in %.1f s\n",
                static_cast<unsigned long long>(kSeed), cases, layouts, refusals,
                std::chrono::duration<double>(std::chrono::steady_clock::now() - started).count());
    for (std::size_t r = 0; r < rules.size(); ++r)
        std::printf("  %4d x %s\n", applied[r], rules[r].what);
    CHECK(failures == 0);
    // Every rule ran at least once (the cycle reaches all of them within 4/3 of their count).
    if (cases > static_cast<int>(rules.size() * 2))
        for (std::size_t r = 0; r < rules.size(); ++r) {
            INFO(rules[r].what);
            CHECK(applied[r] > 0);
        }
}
