// VTK legacy reader (.vtk, ASCII and BINARY = big-endian): POLYDATA and UNSTRUCTURED_GRID
// points with POINT_DATA as SCALARS, VECTORS, NORMALS, TENSORS, TEXTURE_COORDINATES or FIELD
// arrays; cells and CELL_DATA are skipped in both encodings, including VTK 5 OFFSETS blocks.
#include "io/readers.hpp"
#include "io/source.hpp"
#include <charconv>
#include <sstream>

namespace fluidray::detail {

namespace {

enum class Section { None, Points, Cells };

// Legacy writers encode spaces and other special characters in names as %XX.
std::string decode_name(std::string_view s) {
    std::string out;
    for (std::size_t i = 0; i < s.size(); ++i) {
        unsigned v = 0;
        if (s[i] == '%' && i + 2 < s.size() &&
            std::from_chars(s.data() + i + 1, s.data() + i + 3, v, 16).ptr == s.data() + i + 3) {
            out.push_back(static_cast<char>(v));
            i += 2;
        } else {
            out.push_back(s[i]);
        }
    }
    return out;
}

class VtkReader {
  public:
    explicit VtkReader(Source&& s) : s_(std::move(s)) {}

    RawParticles read() {
        read_header();
        bool have_points = false;
        for (;;) {
            s_.skip_space();
            if (s_.at_end()) break;
            const std::size_t at = s_.pos();
            const std::vector<std::string_view> t = split_words(s_.line());
            if (t.empty()) continue;
            const std::string kw = lower(t[0]);
            if (kw == "dataset") {
                if (t.size() < 2) bad_line("DATASET", "a dataset type");
                const std::string type = lower(t[1]);
                if (type != "polydata" && type != "unstructured_grid")
                    s_.fail("unsupported DATASET '" + std::string(t[1]) +
                            "' (only POLYDATA and UNSTRUCTURED_GRID point sets are read)");
                have_dataset_ = true;
            } else if (kw == "points") {
                need_dataset("POINTS");
                if (have_points) s_.fail("two POINTS blocks");
                if (t.size() < 3) bad_line("POINTS", "a count and a type");
                n_points_ = count(t[1], "POINTS");
                const ValueType vt = type_of(t[2], "POINTS");
                raw_.position.resize(checked(3 * n_points_, vt, "POINTS"));
                values(vt, raw_.position.size(), raw_.position.data(), "POINTS");
                have_points = true;
            } else if (kw == "vertices" || kw == "lines" || kw == "polygons" ||
                       kw == "triangle_strips" || kw == "cells") {
                need_dataset(t[0]);
                if (t.size() < 3) bad_line(std::string(t[0]), "two counts");
                skip_cells(std::string(t[0]), count(t[1], t[0]), count(t[2], t[0]));
            } else if (kw == "cell_types") {
                need_dataset("CELL_TYPES");
                if (t.size() < 2) bad_line("CELL_TYPES", "a count");
                skip(ValueType::Int32, count(t[1], "CELL_TYPES"), "CELL_TYPES");
            } else if (kw == "point_data") {
                if (t.size() < 2) bad_line("POINT_DATA", "a count");
                if (!have_points) s_.fail("POINT_DATA before POINTS");
                const std::size_t n = count(t[1], "POINT_DATA");
                if (n != n_points_) {
                    std::ostringstream m;
                    m << "mismatched array lengths: POINT_DATA has " << n
                      << " entries but POINTS has " << n_points_;
                    s_.fail(m.str());
                }
                section_ = Section::Points;
                section_count_ = n;
            } else if (kw == "cell_data") {
                if (t.size() < 2) bad_line("CELL_DATA", "a count");
                section_ = Section::Cells;
                section_count_ = count(t[1], "CELL_DATA");
            } else if (kw == "scalars") {
                if (t.size() < 3) bad_line("SCALARS", "a name and a type");
                // Range-checked before it narrows to int (2^32 + 1 must not read as 1).
                const std::size_t nc = t.size() >= 4 ? count(t[3], "SCALARS") : 1;
                if (nc < 1 || nc > 4)
                    s_.fail("SCALARS '" + std::string(t[1]) + "' has " + std::to_string(nc) +
                            " components (1 to 4 allowed)");
                const ValueType vt = type_of(t[2], "SCALARS");
                if (s_.accept_word("LOOKUP_TABLE")) s_.line();
                attribute(decode_name(t[1]), vt, static_cast<int>(nc), section_count_, "SCALARS");
            } else if (kw == "vectors" || kw == "normals") {
                if (t.size() < 3) bad_line(std::string(t[0]), "a name and a type");
                attribute(decode_name(t[1]), type_of(t[2], t[0]), 3, section_count_, t[0]);
            } else if (kw == "texture_coordinates") {
                if (t.size() < 4) bad_line("TEXTURE_COORDINATES", "a name, a dimension and a type");
                const std::size_t dim = count(t[2], "TEXTURE_COORDINATES");
                if (dim < 1 || dim > 3) s_.fail("TEXTURE_COORDINATES dimension must be 1 to 3");
                attribute(decode_name(t[1]), type_of(t[3], t[0]), static_cast<int>(dim),
                          section_count_, t[0]);
            } else if (kw == "tensors" || kw == "tensors6") {
                if (t.size() < 3) bad_line(std::string(t[0]), "a name and a type");
                attribute(decode_name(t[1]), type_of(t[2], t[0]), kw == "tensors" ? 9 : 6,
                          section_count_, t[0]);
            } else if (kw == "color_scalars") {
                if (t.size() < 3) bad_line("COLOR_SCALARS", "a name and a count");
                const std::size_t nv = count(t[2], "COLOR_SCALARS");
                if (nv > 4) s_.fail("COLOR_SCALARS has more than 4 values per entry");
                skip(binary_ ? ValueType::UInt8 : ValueType::Float32, section_count_ * nv,
                     "COLOR_SCALARS");
            } else if (kw == "lookup_table") {
                if (t.size() < 3) bad_line("LOOKUP_TABLE", "a name and a size");
                const std::size_t n = count(t[2], "LOOKUP_TABLE");
                skip(binary_ ? ValueType::UInt8 : ValueType::Float32, 4 * n, "LOOKUP_TABLE");
            } else if (kw == "field") {
                if (t.size() < 3) bad_line("FIELD", "a name and an array count");
                field(count(t[2], "FIELD"));
            } else if (kw == "metadata") {
                s_.skip_until_blank_line();
            } else {
                std::ostringstream m;
                m << "unexpected keyword '" << t[0].substr(0, 40) << "' at byte " << at
                  << " (malformed or truncated file?)";
                s_.fail(m.str());
            }
        }
        if (!have_dataset_) s_.fail("malformed header: no DATASET line");
        if (!have_points) s_.fail("no POINTS block");
        return std::move(raw_);
    }

  private:
    void read_header() {
        const std::string_view first = s_.line();
        if (first.size() < 5 || !iequals(first.substr(0, 5), "# vtk"))
            s_.fail("malformed header: the first line must be '# vtk DataFile Version x.x'");
        if (s_.at_end()) s_.fail("malformed header: no title line");
        s_.line(); // title
        const std::vector<std::string_view> t = split_words(s_.line());
        if (t.size() == 1 && iequals(t[0], "ascii"))
            binary_ = false;
        else if (t.size() == 1 && iequals(t[0], "binary"))
            binary_ = true;
        else
            s_.fail("malformed header: line 3 must be ASCII or BINARY");
    }

    [[noreturn]] void bad_line(const std::string& kw, const char* expected) {
        s_.fail("malformed " + kw + " line: expected " + expected);
    }
    void need_dataset(std::string_view kw) {
        if (!have_dataset_) s_.fail("malformed header: " + std::string(kw) + " before DATASET");
    }

    std::size_t count(std::string_view t, std::string_view kw) {
        // Larger counts cannot come from a real file and would overflow the size products.
        std::size_t v = 0;
        if (!parse_count(t, std::size_t(1) << 40, v))
            s_.fail("malformed " + std::string(kw) + " line: '" + std::string(t.substr(0, 40)) +
                    "' is not a count (0 to 2^40)");
        return v;
    }

    ValueType type_of(std::string_view t, std::string_view kw) {
        ValueType vt;
        if (!vtk_value_type(t, vt))
            s_.fail("unsupported data type '" + std::string(t.substr(0, 40)) + "' in " +
                    std::string(kw));
        return vt;
    }

    // n values must fit in what is left of the file before anything is allocated.
    std::size_t checked(std::size_t n, ValueType vt, const std::string& what) {
        const std::size_t min_bytes = binary_ ? value_size(vt) : 2;
        if (n > s_.remaining() / min_bytes + 1) {
            std::ostringstream m;
            m << (binary_ ? "truncated binary data in " : "unexpected end of file in ") << what
              << ": " << n << " values announced, the file has " << s_.remaining() << " bytes left";
            s_.fail(m.str());
        }
        return n;
    }

    void values(ValueType vt, std::size_t n, double* out, const std::string& what) {
        if (binary_)
            s_.read_binary(vt, Endian::Big, n, out, what);
        else
            s_.read_ascii(n, out, what);
    }

    void skip(ValueType vt, std::size_t n, const std::string& what) {
        checked(n, vt, what);
        if (binary_)
            s_.skip_binary(n * value_size(vt), what);
        else
            s_.skip_ascii(n, what);
    }

    // Cells: the classic layout (size int32 values) or VTK 5's OFFSETS / CONNECTIVITY pair.
    void skip_cells(const std::string& kw, std::size_t n, std::size_t size) {
        if (s_.accept_word("OFFSETS")) {
            const std::vector<std::string_view> ot = split_words(s_.line());
            if (ot.empty()) bad_line("OFFSETS", "a type");
            skip(type_of(ot[0], "OFFSETS"), n, kw + " OFFSETS");
            s_.skip_space();
            if (!s_.accept_word("CONNECTIVITY"))
                s_.fail("malformed " + kw + " block: no CONNECTIVITY after OFFSETS");
            const std::vector<std::string_view> ct = split_words(s_.line());
            if (ct.empty()) bad_line("CONNECTIVITY", "a type");
            skip(type_of(ct[0], "CONNECTIVITY"), size, kw + " CONNECTIVITY");
        } else {
            skip(ValueType::Int32, size, kw);
        }
    }

    void attribute(std::string name, ValueType vt, int nc, std::size_t n, std::string_view kw) {
        const std::string what = std::string(kw) + " '" + name + "'";
        if (section_ == Section::None) s_.fail(what + " outside POINT_DATA or CELL_DATA");
        const std::size_t total = n * static_cast<std::size_t>(nc);
        if (section_ == Section::Cells) {
            skip(vt, total, what);
            return;
        }
        RawArray a;
        a.name = std::move(name);
        a.components = nc;
        a.values.resize(checked(total, vt, what));
        values(vt, total, a.values.data(), what);
        raw_.arrays.push_back(std::move(a));
    }

    void field(std::size_t arrays) {
        for (std::size_t k = 0; k < arrays; ++k) {
            s_.skip_space();
            const std::vector<std::string_view> t = split_words(s_.line());
            if (t.empty())
                s_.fail("unexpected end of file in FIELD (array " + std::to_string(k) + ")");
            if (iequals(t[0], "NULL_ARRAY")) continue;
            if (t.size() < 4) bad_line("FIELD array", "name numComponents numTuples type");
            const std::string name = decode_name(t[0]);
            const std::size_t nc = count(t[1], "FIELD array");
            const std::size_t nt = count(t[2], "FIELD array");
            const ValueType vt = type_of(t[3], "FIELD array");
            const std::string what = "FIELD array '" + name + "'";
            if (nc < 1 || nc > 1024) s_.fail(what + " has " + std::to_string(nc) + " components");
            if (section_ == Section::Points) {
                if (nt != section_count_) {
                    std::ostringstream m;
                    m << "mismatched array lengths: " << what << " has " << nt
                      << " tuples but there are " << section_count_ << " points";
                    s_.fail(m.str());
                }
                RawArray a;
                a.name = name;
                a.components = static_cast<int>(nc);
                a.values.resize(checked(nc * nt, vt, what));
                values(vt, nc * nt, a.values.data(), what);
                raw_.arrays.push_back(std::move(a));
            } else {
                // Cell data, or dataset field data (TIME, CYCLE) before any section.
                skip(vt, nc * nt, what);
            }
            if (s_.accept_word("METADATA")) {
                s_.line();
                s_.skip_until_blank_line();
            }
        }
    }

    Source s_;
    RawParticles raw_;
    bool binary_ = false;
    bool have_dataset_ = false;
    std::size_t n_points_ = 0;
    Section section_ = Section::None;
    std::size_t section_count_ = 0;
};

} // namespace

RawParticles read_vtk(Source s) {
    return VtkReader(std::move(s)).read();
}

} // namespace fluidray::detail
