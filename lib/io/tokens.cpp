// The one tokenizer of the text formats: blanks, words, delimited fields, case-insensitive
// comparison, numbers and counts.
#include "io/tokens.hpp"
#include <algorithm>
#include <cctype>
#include <charconv>

namespace fluidray::detail {

bool is_blank(char c) {
    return c == ' ' || c == '\t' || c == '\r' || c == '\n' || c == '\f' || c == '\v';
}

std::string_view next_word(std::string_view text, std::size_t& pos) {
    while (pos < text.size() && is_blank(text[pos]))
        ++pos;
    const std::size_t b = pos;
    while (pos < text.size() && !is_blank(text[pos]))
        ++pos;
    return text.substr(b < text.size() ? b : text.size(), pos - b);
}

void split_words(std::string_view line, std::vector<std::string_view>& out) {
    out.clear();
    std::size_t pos = 0;
    for (std::string_view w = next_word(line, pos); !w.empty(); w = next_word(line, pos))
        out.push_back(w);
}

std::vector<std::string_view> split_words(std::string_view line) {
    std::vector<std::string_view> out;
    split_words(line, out);
    return out;
}

std::string lower(std::string_view s) {
    std::string r(s);
    for (char& c : r)
        c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
    return r;
}

bool iequals(std::string_view a, std::string_view b) {
    return a.size() == b.size() && std::equal(a.begin(), a.end(), b.begin(), [](char x, char y) {
               return std::tolower(static_cast<unsigned char>(x)) ==
                      std::tolower(static_cast<unsigned char>(y));
           });
}

std::string_view trim(std::string_view s) {
    const auto strip = [](char c) { return is_blank(c) || c == '"' || c == '\''; };
    while (!s.empty() && strip(s.front()))
        s.remove_prefix(1);
    while (!s.empty() && strip(s.back()))
        s.remove_suffix(1);
    return s;
}

void split_fields(std::string_view line, char delim, std::vector<std::string_view>& out) {
    if (delim == ' ') {
        split_words(line, out);
        return;
    }
    out.clear();
    std::size_t b = 0;
    for (;;) {
        const std::size_t e = line.find(delim, b);
        out.push_back(trim(line.substr(b, e == std::string_view::npos ? e : e - b)));
        if (e == std::string_view::npos) break;
        b = e + 1;
    }
}

bool parse_number(std::string_view s, double& out) {
    if (!s.empty() && s.front() == '+') {
        s.remove_prefix(1);
        if (!s.empty() && s.front() == '-') return false; // "+-1"
    }
    if (s.empty()) return false;
    const auto r = std::from_chars(s.data(), s.data() + s.size(), out);
    return r.ec == std::errc() && r.ptr == s.data() + s.size();
}

bool parse_count(std::string_view s, std::size_t max, std::size_t& out) {
    std::size_t v = 0;
    const auto r = std::from_chars(s.data(), s.data() + s.size(), v);
    if (s.empty() || r.ec != std::errc() || r.ptr != s.data() + s.size() || v > max) return false;
    out = v;
    return true;
}

} // namespace fluidray::detail
