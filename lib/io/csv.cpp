// CSV reader: one header line of column names, then one particle per line. Delimiter: comma
// (or semicolon, tab, or blanks when the header has no comma); spaces and quotes around names
// and values are ignored; blank lines and lines starting with '#' are skipped.
#include "io/readers.hpp"
#include "io/source.hpp"
#include <sstream>

namespace fluidray::detail {

namespace {

std::string_view trim(std::string_view s) {
    while (!s.empty() &&
           (s.front() == ' ' || s.front() == '\t' || s.front() == '"' || s.front() == '\''))
        s.remove_prefix(1);
    while (!s.empty() && (s.back() == ' ' || s.back() == '\t' || s.back() == '"' ||
                          s.back() == '\'' || s.back() == '\r'))
        s.remove_suffix(1);
    return s;
}

bool blank_or_comment(std::string_view l) {
    const std::string_view t = trim(l);
    return t.empty() || t.front() == '#';
}

// Splits on `delim`; delim == ' ' means runs of blanks.
void split(std::string_view line, char delim, std::vector<std::string_view>& out) {
    out.clear();
    if (delim == ' ') {
        std::size_t i = 0;
        while (i < line.size()) {
            while (i < line.size() && (line[i] == ' ' || line[i] == '\t'))
                ++i;
            const std::size_t b = i;
            while (i < line.size() && line[i] != ' ' && line[i] != '\t')
                ++i;
            if (i > b) out.push_back(line.substr(b, i - b));
        }
        return;
    }
    std::size_t b = 0;
    for (;;) {
        const std::size_t e = line.find(delim, b);
        out.push_back(
            trim(line.substr(b, e == std::string_view::npos ? std::string_view::npos : e - b)));
        if (e == std::string_view::npos) break;
        b = e + 1;
    }
}

} // namespace

RawParticles read_csv(const std::string& path) {
    Source s(path);
    std::size_t line_no = 0;
    std::string_view header;
    while (!s.at_end()) {
        header = s.line();
        ++line_no;
        if (!blank_or_comment(header)) break;
        header = {};
    }
    if (header.empty()) s.fail("malformed CSV: no header line");
    char delim = ' ';
    if (header.find(',') != std::string_view::npos)
        delim = ',';
    else if (header.find(';') != std::string_view::npos)
        delim = ';';
    else if (header.find('\t') != std::string_view::npos)
        delim = '\t';
    std::vector<std::string_view> fields;
    split(header, delim, fields);
    std::vector<std::string> names;
    for (std::size_t c = 0; c < fields.size(); ++c) {
        const std::string_view n = trim(fields[c]);
        if (n.empty())
            s.fail("malformed CSV header: column " + std::to_string(c + 1) + " has no name");
        double dummy;
        if (parse_number(n, dummy))
            s.fail(
                "malformed CSV header: the first line must name the columns (found the number '" +
                std::string(n) + "')");
        names.emplace_back(n);
    }
    std::vector<std::vector<double>> columns(names.size());
    while (!s.at_end()) {
        const std::string_view l = s.line();
        ++line_no;
        if (blank_or_comment(l)) continue;
        split(l, delim, fields);
        if (fields.size() != names.size()) {
            std::ostringstream m;
            m << "mismatched array lengths: line " << line_no << " has " << fields.size()
              << " values but the header names " << names.size() << " columns";
            s.fail(m.str());
        }
        for (std::size_t c = 0; c < fields.size(); ++c) {
            double v;
            if (!parse_number(trim(fields[c]), v)) {
                std::ostringstream m;
                m << "line " << line_no << ", column '" << names[c] << "': '"
                  << trim(fields[c]).substr(0, 40) << "' is not a number";
                s.fail(m.str());
            }
            columns[c].push_back(v);
        }
    }
    return table_to_raw(path, names, columns);
}

} // namespace fluidray::detail
