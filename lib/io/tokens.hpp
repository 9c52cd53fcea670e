// The one tokenizer of the text formats (VTK, PLY, CSV, OBJ): what a blank is, how a line
// splits into words or delimited fields, and how a word becomes a number or a count.
#pragma once
#include <cstddef>
#include <string>
#include <string_view>
#include <vector>

namespace fluidray::detail {

// Space, tab, CR, LF, FF or VT: the separators of every text format read here.
bool is_blank(char c);

// The next run of non-blanks in `text` at or after `pos` ("" when only blanks are left);
// `pos` moves past it.
std::string_view next_word(std::string_view text, std::size_t& pos);

// Every word of `line`, in order, into `out` (cleared first).
void split_words(std::string_view line, std::vector<std::string_view>& out);
std::vector<std::string_view> split_words(std::string_view line);

// Lower-case copy (ASCII), and comparison ignoring ASCII case (keywords, array names).
std::string lower(std::string_view s);
bool iequals(std::string_view a, std::string_view b);

// `s` without the blanks and the quotes (" and ') around it.
std::string_view trim(std::string_view s);

// The fields of a delimited line (CSV): split at every `delim`, each trimmed; an empty line
// gives one empty field. delim ' ' means "runs of blanks" (split_words).
void split_fields(std::string_view line, char delim, std::vector<std::string_view>& out);

// A decimal number (leading '+' allowed; "nan"/"inf" accepted). False if `s` is not
// entirely a number.
bool parse_number(std::string_view s, double& out);

// A non-negative decimal integer of at most `max`. False if `s` is not entirely one.
bool parse_count(std::string_view s, std::size_t max, std::size_t& out);

} // namespace fluidray::detail
