// PLY reader (ascii, binary_little_endian, binary_big_endian): the scalar properties of the
// vertex element become columns; other elements and list properties are skipped.
#include "io/readers.hpp"
#include "io/source.hpp"
#include <algorithm>
#include <sstream>

namespace fluidray::detail {

namespace {

struct Property {
    std::string name;
    ValueType type = ValueType::Float32;
    bool list = false;
    ValueType count_type = ValueType::UInt8; // lists only
};

struct Element {
    std::string name;
    std::size_t count = 0;
    std::vector<Property> properties;
};

} // namespace

RawParticles read_ply(Source s) {
    auto header_fail = [&](const std::string& m) { s.fail("malformed PLY header: " + m); };
    if (!iequals(s.line(), "ply")) header_fail("the first line must be 'ply'");
    enum class Format { Ascii, Little, Big } format = Format::Ascii;
    bool have_format = false;
    std::vector<Element> elements;
    for (;;) {
        if (s.at_end()) header_fail("no end_header line");
        const std::vector<std::string_view> t = split_words(s.line());
        if (t.empty()) continue;
        const std::string kw = lower(t[0]);
        if (kw == "end_header") break;
        if (kw == "comment" || kw == "obj_info") continue;
        if (kw == "format") {
            if (t.size() < 2) header_fail("format line without a format");
            const std::string f = lower(t[1]);
            if (f == "ascii")
                format = Format::Ascii;
            else if (f == "binary_little_endian")
                format = Format::Little;
            else if (f == "binary_big_endian")
                format = Format::Big;
            else
                header_fail("unknown format '" + std::string(t[1]) + "'");
            have_format = true;
        } else if (kw == "element") {
            if (t.size() < 3) header_fail("element line needs a name and a count");
            Element e;
            e.name = std::string(t[1]);
            if (!parse_count(t[2], std::size_t(1) << 40, e.count))
                header_fail("element '" + e.name + "' has a bad count '" + std::string(t[2]) + "'");
            elements.push_back(std::move(e));
        } else if (kw == "property") {
            if (elements.empty()) header_fail("property before any element");
            Property p;
            if (t.size() >= 2 && iequals(t[1], "list")) {
                if (t.size() < 5)
                    header_fail("list property needs a count type, an item type and a name");
                p.list = true;
                if (!ply_value_type(t[2], p.count_type) || !ply_value_type(t[3], p.type))
                    header_fail("unknown type in list property '" + std::string(t[4]) + "'");
                p.name = std::string(t[4]);
            } else {
                if (t.size() < 3) header_fail("property line needs a type and a name");
                if (!ply_value_type(t[1], p.type))
                    header_fail("unknown property type '" + std::string(t[1]) + "'");
                p.name = std::string(t[2]);
            }
            elements.back().properties.push_back(std::move(p));
        } else {
            header_fail("unexpected line starting with '" + std::string(t[0].substr(0, 40)) + "'");
        }
    }
    if (!have_format) header_fail("no format line");

    const Endian endian = format == Format::Big ? Endian::Big : Endian::Little;
    std::vector<std::string> names;
    std::vector<std::vector<double>> columns;
    bool have_vertex = false;
    for (const Element& e : elements) {
        const bool vertex = !have_vertex && iequals(e.name, "vertex");
        std::vector<int> column_of(e.properties.size(), -1);
        if (vertex) {
            have_vertex = true;
            for (std::size_t p = 0; p < e.properties.size(); ++p)
                if (!e.properties[p].list) {
                    column_of[p] = static_cast<int>(names.size());
                    names.push_back(e.properties[p].name);
                    columns.emplace_back();
                    columns.back().reserve(std::min(e.count, s.remaining()));
                }
        }
        const std::string what = "element '" + e.name + "'";
        // Records without properties take no bytes: a count of 2^40 must not loop 2^40 times.
        if (e.properties.empty()) continue;
        if (format == Format::Ascii) {
            for (std::size_t r = 0; r < e.count; ++r)
                for (std::size_t p = 0; p < e.properties.size(); ++p) {
                    const Property& pr = e.properties[p];
                    if (pr.list) {
                        const double n = s.ascii_value(what);
                        if (!(n >= 0 && n < 1e6)) s.fail("bad list length in " + what);
                        s.skip_ascii(static_cast<std::size_t>(n), what);
                    } else {
                        const double v = s.ascii_value(what);
                        if (column_of[p] >= 0)
                            columns[static_cast<std::size_t>(column_of[p])].push_back(v);
                    }
                }
            continue;
        }
        bool fixed = true;
        std::size_t record = 0;
        std::vector<std::size_t> offset(e.properties.size());
        for (std::size_t p = 0; p < e.properties.size(); ++p) {
            offset[p] = record;
            fixed = fixed && !e.properties[p].list;
            record += value_size(e.properties[p].type);
        }
        if (fixed) {
            // One bounds check for the whole element, then plain strided decoding.
            if (record > 0 && e.count > s.remaining() / record) {
                std::ostringstream m;
                m << "truncated binary data in " << what << ": " << e.count << " records of "
                  << record << " bytes announced, the file has " << s.remaining() << " bytes left";
                s.fail(m.str());
            }
            const char* base = s.take(e.count * record, what);
            for (std::size_t p = 0; p < e.properties.size(); ++p) {
                if (column_of[p] < 0) continue;
                std::vector<double>& col = columns[static_cast<std::size_t>(column_of[p])];
                col.resize(e.count);
                for (std::size_t r = 0; r < e.count; ++r)
                    col[r] =
                        decode_value(e.properties[p].type, endian, base + r * record + offset[p]);
            }
            continue;
        }
        for (std::size_t r = 0; r < e.count; ++r)
            for (std::size_t p = 0; p < e.properties.size(); ++p) {
                const Property& pr = e.properties[p];
                if (pr.list) {
                    const double n = s.binary_value(pr.count_type, endian, what);
                    if (!(n >= 0 && n <= static_cast<double>(s.remaining())))
                        s.fail("bad list length in " + what);
                    s.skip_binary(static_cast<std::size_t>(n) * value_size(pr.type), what);
                } else {
                    const double v = s.binary_value(pr.type, endian, what);
                    if (column_of[p] >= 0)
                        columns[static_cast<std::size_t>(column_of[p])].push_back(v);
                }
            }
    }
    if (!have_vertex) s.fail("no vertex element");
    return table_to_raw(s.path(), names, columns);
}

} // namespace fluidray::detail
