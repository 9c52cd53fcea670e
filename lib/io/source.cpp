// In-memory particle file with a cursor: tokens, lines, ASCII numbers and binary blocks
// converted to double with byte swapping done in one pass over the block.
#include "io/source.hpp"
#include "fluidray/error.hpp"
#include <algorithm>
#include <cstring>
#include <fstream>
#include <sstream>
#include <sys/stat.h>

namespace fluidray::detail {

namespace {

constexpr bool host_little() {
#if defined(__BYTE_ORDER__) && __BYTE_ORDER__ == __ORDER_BIG_ENDIAN__
    return false;
#else
    return true;
#endif
}

template <typename T, typename U>
void convert_block(const char* src, std::size_t n, bool swap, double* out) {
    static_assert(sizeof(T) == sizeof(U), "storage and value types differ in size");
    for (std::size_t i = 0; i < n; ++i) {
        U u;
        std::memcpy(&u, src + i * sizeof(U), sizeof(U));
        if (swap) {
            if constexpr (sizeof(U) == 2)
                u = __builtin_bswap16(u);
            else if constexpr (sizeof(U) == 4)
                u = __builtin_bswap32(u);
            else if constexpr (sizeof(U) == 8)
                u = __builtin_bswap64(u);
        }
        T v;
        std::memcpy(&v, &u, sizeof(T));
        out[i] = static_cast<double>(v);
    }
}

} // namespace

std::size_t value_size(ValueType t) {
    switch (t) {
    case ValueType::Int8:
    case ValueType::UInt8:
        return 1;
    case ValueType::Int16:
    case ValueType::UInt16:
        return 2;
    case ValueType::Int32:
    case ValueType::UInt32:
    case ValueType::Float32:
        return 4;
    case ValueType::Int64:
    case ValueType::UInt64:
    case ValueType::Float64:
        return 8;
    }
    return 0;
}

bool vtk_value_type(std::string_view name, ValueType& out) {
    // "long" is 8 bytes as VTK writes it on LP64 systems (Linux, macOS); vtkIdType is
    // written by the legacy writer as 32-bit int.
    static const std::pair<const char*, ValueType> table[] = {
        {"char", ValueType::Int8},
        {"signed_char", ValueType::Int8},
        {"unsigned_char", ValueType::UInt8},
        {"short", ValueType::Int16},
        {"unsigned_short", ValueType::UInt16},
        {"int", ValueType::Int32},
        {"unsigned_int", ValueType::UInt32},
        {"vtkidtype", ValueType::Int32},
        {"long", ValueType::Int64},
        {"unsigned_long", ValueType::UInt64},
        {"vtktypeint64", ValueType::Int64},
        {"vtktypeuint64", ValueType::UInt64},
        {"long_long", ValueType::Int64},
        {"unsigned_long_long", ValueType::UInt64},
        {"float", ValueType::Float32},
        {"double", ValueType::Float64},
    };
    for (const auto& [n, t] : table)
        if (iequals(name, n)) {
            out = t;
            return true;
        }
    return false;
}

bool ply_value_type(std::string_view name, ValueType& out) {
    static const std::pair<const char*, ValueType> table[] = {
        {"char", ValueType::Int8},      {"int8", ValueType::Int8},
        {"uchar", ValueType::UInt8},    {"uint8", ValueType::UInt8},
        {"short", ValueType::Int16},    {"int16", ValueType::Int16},
        {"ushort", ValueType::UInt16},  {"uint16", ValueType::UInt16},
        {"int", ValueType::Int32},      {"int32", ValueType::Int32},
        {"uint", ValueType::UInt32},    {"uint32", ValueType::UInt32},
        {"float", ValueType::Float32},  {"float32", ValueType::Float32},
        {"double", ValueType::Float64}, {"float64", ValueType::Float64},
        {"int64", ValueType::Int64},    {"uint64", ValueType::UInt64},
    };
    for (const auto& [n, t] : table)
        if (iequals(name, n)) {
            out = t;
            return true;
        }
    return false;
}

Source::Source(const std::string& path) : path_(path) {
    struct stat st {};
    if (::stat(path.c_str(), &st) != 0) fail("file not found");
    if (S_ISDIR(st.st_mode)) fail("is a directory, not a particle file");
    std::ifstream in(path, std::ios::binary);
    if (!in) fail("cannot open file for reading");
    data_.resize(static_cast<std::size_t>(st.st_size));
    in.read(data_.data(), static_cast<std::streamsize>(data_.size()));
    if (static_cast<std::size_t>(in.gcount()) != data_.size()) fail("read error");
}

Source Source::from_memory(std::string name, std::string bytes) {
    Source s;
    s.path_ = std::move(name);
    s.data_ = std::move(bytes);
    return s;
}

void Source::fail(const std::string& message) const {
    throw Error(Stage::IO, path_ + ": " + message);
}

void Source::skip_space() {
    while (pos_ < data_.size() && is_blank(data_[pos_]))
        ++pos_;
}

std::string_view Source::token() {
    return next_word(data_, pos_);
}

std::string_view Source::line() {
    const std::size_t b = pos_;
    while (pos_ < data_.size() && data_[pos_] != '\n')
        ++pos_;
    std::size_t e = pos_;
    if (pos_ < data_.size()) ++pos_; // the LF
    if (e > b && data_[e - 1] == '\r') --e;
    return std::string_view(data_).substr(b, e - b);
}

bool Source::accept_word(std::string_view word) {
    std::size_t p = pos_;
    while (p < data_.size() && is_blank(data_[p]))
        ++p;
    if (data_.size() - p < word.size()) return false;
    if (!iequals(std::string_view(data_).substr(p, word.size()), word)) return false;
    const std::size_t e = p + word.size();
    if (e < data_.size() && !is_blank(data_[e])) return false;
    pos_ = e;
    return true;
}

void Source::skip_until_blank_line() {
    while (!at_end()) {
        const std::string_view l = line();
        if (std::all_of(l.begin(), l.end(), is_blank)) return;
    }
}

double Source::ascii_value(const std::string& what) {
    const std::string_view t = token();
    if (t.empty()) fail("unexpected end of file while reading " + what);
    double v;
    if (!parse_number(t, v))
        fail("'" + std::string(t.substr(0, 40)) + "' is not a number (in " + what + ")");
    return v;
}

void Source::read_ascii(std::size_t n, double* out, const std::string& what) {
    for (std::size_t i = 0; i < n; ++i) {
        const std::string_view t = token();
        if (t.empty()) {
            std::ostringstream s;
            s << "unexpected end of file while reading " << what << " (got " << i << " of " << n
              << " values)";
            fail(s.str());
        }
        if (!parse_number(t, out[i])) {
            std::ostringstream s;
            s << "'" << t.substr(0, 40) << "' is not a number (value " << i << " of " << what
              << ")";
            fail(s.str());
        }
    }
}

void Source::skip_ascii(std::size_t n, const std::string& what) {
    for (std::size_t i = 0; i < n; ++i)
        if (token().empty()) {
            std::ostringstream s;
            s << "unexpected end of file while reading " << what << " (got " << i << " of " << n
              << " values)";
            fail(s.str());
        }
}

void Source::skip_binary(std::size_t bytes, const std::string& what) {
    if (bytes > remaining()) {
        std::ostringstream s;
        s << "truncated binary data in " << what << ": needs " << bytes << " bytes at offset "
          << pos_ << ", the file has " << remaining() << " left";
        fail(s.str());
    }
    pos_ += bytes;
}

void Source::read_binary(ValueType t, Endian e, std::size_t n, double* out,
                         const std::string& what) {
    const std::size_t size = value_size(t);
    if (n > remaining() / size) {
        std::ostringstream s;
        s << "truncated binary data in " << what << ": needs " << n * size << " bytes at offset "
          << pos_ << ", the file has " << remaining() << " left";
        fail(s.str());
    }
    const char* src = data_.data() + pos_;
    const bool swap = (e == Endian::Little) != host_little();
    switch (t) {
    case ValueType::Int8:
        convert_block<int8_t, uint8_t>(src, n, false, out);
        break;
    case ValueType::UInt8:
        convert_block<uint8_t, uint8_t>(src, n, false, out);
        break;
    case ValueType::Int16:
        convert_block<int16_t, uint16_t>(src, n, swap, out);
        break;
    case ValueType::UInt16:
        convert_block<uint16_t, uint16_t>(src, n, swap, out);
        break;
    case ValueType::Int32:
        convert_block<int32_t, uint32_t>(src, n, swap, out);
        break;
    case ValueType::UInt32:
        convert_block<uint32_t, uint32_t>(src, n, swap, out);
        break;
    case ValueType::Int64:
        convert_block<int64_t, uint64_t>(src, n, swap, out);
        break;
    case ValueType::UInt64:
        convert_block<uint64_t, uint64_t>(src, n, swap, out);
        break;
    case ValueType::Float32:
        convert_block<float, uint32_t>(src, n, swap, out);
        break;
    case ValueType::Float64:
        convert_block<double, uint64_t>(src, n, swap, out);
        break;
    }
    pos_ += n * size;
}

const char* Source::take(std::size_t bytes, const std::string& what) {
    const char* p = data_.data() + pos_;
    skip_binary(bytes, what);
    return p;
}

double decode_value(ValueType t, Endian e, const char* src) {
    double v = 0.0;
    const bool swap = (e == Endian::Little) != host_little();
    switch (t) {
    case ValueType::Int8:
        convert_block<int8_t, uint8_t>(src, 1, false, &v);
        break;
    case ValueType::UInt8:
        convert_block<uint8_t, uint8_t>(src, 1, false, &v);
        break;
    case ValueType::Int16:
        convert_block<int16_t, uint16_t>(src, 1, swap, &v);
        break;
    case ValueType::UInt16:
        convert_block<uint16_t, uint16_t>(src, 1, swap, &v);
        break;
    case ValueType::Int32:
        convert_block<int32_t, uint32_t>(src, 1, swap, &v);
        break;
    case ValueType::UInt32:
        convert_block<uint32_t, uint32_t>(src, 1, swap, &v);
        break;
    case ValueType::Int64:
        convert_block<int64_t, uint64_t>(src, 1, swap, &v);
        break;
    case ValueType::UInt64:
        convert_block<uint64_t, uint64_t>(src, 1, swap, &v);
        break;
    case ValueType::Float32:
        convert_block<float, uint32_t>(src, 1, swap, &v);
        break;
    case ValueType::Float64:
        convert_block<double, uint64_t>(src, 1, swap, &v);
        break;
    }
    return v;
}

double Source::binary_value(ValueType t, Endian e, const std::string& what) {
    double v = 0.0;
    read_binary(t, e, 1, &v, what);
    return v;
}

} // namespace fluidray::detail
