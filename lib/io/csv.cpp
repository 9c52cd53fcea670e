// CSV reader: one header line of column names, then one particle per line. Delimiter: comma
// (or semicolon, tab, or blanks when the header has no comma); spaces and quotes around names
// and values are ignored; blank lines and lines starting with '#' are skipped.
#include "io/readers.hpp"
#include "io/source.hpp"
#include <sstream>

namespace fluidray::detail {

namespace {

bool blank_or_comment(std::string_view l) {
    const std::string_view t = trim(l);
    return t.empty() || t.front() == '#';
}

} // namespace

RawParticles read_csv(Source s) {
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
    split_fields(header, delim, fields);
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
        split_fields(l, delim, fields);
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
    return table_to_raw(s.path(), names, columns);
}

} // namespace fluidray::detail
