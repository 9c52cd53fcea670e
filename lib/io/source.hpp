// A particle file held in memory with a read cursor: the words (io/tokens.hpp), lines and
// (byte-swapped) binary blocks the VTK, PLY, CSV and OBJ readers share. Every error names
// the file.
#pragma once
#include <cstddef>
#include <cstdint>
#include "io/tokens.hpp"
#include <string>
#include <string_view>
#include <vector>

namespace fluidray::detail {

// Scalar types of particle files (VTK and PLY names both map here).
enum class ValueType : int {
    Int8,
    UInt8,
    Int16,
    UInt16,
    Int32,
    UInt32,
    Int64,
    UInt64,
    Float32,
    Float64
};

std::size_t value_size(ValueType t);
// VTK legacy type name ("float", "unsigned_int", "vtktypeint64", ...); false if unknown.
bool vtk_value_type(std::string_view name, ValueType& out);
// PLY type name ("float", "float32", "uchar", "uint8", ...); false if unknown.
bool ply_value_type(std::string_view name, ValueType& out);

enum class Endian { Little, Big };

class Source {
  public:
    // Reads the whole file; throws Error(Stage::IO) if it cannot be opened or read.
    explicit Source(const std::string& path);
    // The bytes of a file already in memory (fuzzing, tests); `name` stands for its path.
    static Source from_memory(std::string name, std::string bytes);

    const std::string& path() const { return path_; }
    std::size_t pos() const { return pos_; }
    std::size_t remaining() const { return data_.size() - pos_; }
    bool at_end() const { return pos_ >= data_.size(); }

    // Skips spaces, tabs, CR and LF.
    void skip_space();
    // Next word (next_word: blank-separated; "" at the end of the file).
    std::string_view token();
    // Rest of the current line without its CR/LF; the cursor moves past the LF.
    std::string_view line();
    // True (and consumed) when the bytes at the cursor, after whitespace, are `word`
    // (case-insensitive) followed by whitespace. Does not move otherwise: safe before
    // binary data, where a peek must not consume raw bytes.
    bool accept_word(std::string_view word);
    // Skips lines until an empty one (VTK 5 METADATA blocks).
    void skip_until_blank_line();

    // n ASCII numbers into out (converted to double). `what` names the block for errors.
    void read_ascii(std::size_t n, double* out, const std::string& what);
    void skip_ascii(std::size_t n, const std::string& what);
    // n raw binary values, converted to double.
    void read_binary(ValueType t, Endian e, std::size_t n, double* out, const std::string& what);
    void skip_binary(std::size_t bytes, const std::string& what);
    // One ASCII number, for records read one value at a time (PLY ascii).
    double ascii_value(const std::string& what);
    // One binary value.
    double binary_value(ValueType t, Endian e, const std::string& what);
    // The next `bytes` raw bytes (the cursor moves past them); throws when truncated.
    const char* take(std::size_t bytes, const std::string& what);

    // Throws Error(Stage::IO, "<path>: <message>").
    [[noreturn]] void fail(const std::string& message) const;

  private:
    Source() = default;
    std::string path_;
    std::string data_;
    std::size_t pos_ = 0;
};

// One binary value at `src`, converted to double.
double decode_value(ValueType t, Endian e, const char* src);

} // namespace fluidray::detail
