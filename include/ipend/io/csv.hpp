// SPDX-License-Identifier: MIT
#pragma once

/// The one CSV dialect of the files ipend reads (run CSVs, plans, recorded inputs): lines end in
/// LF or CRLF, a UTF-8 byte order mark before the header is skipped, fields are separated by
/// commas with blanks around them ignored, blank lines are skipped, every cell is a number in
/// ipend/io/numbers.hpp's syntax. Every error is one line `file:line: column: message`.

#include <istream>
#include <string>
#include <vector>

#include "ipend/core/check.hpp"
#include "ipend/io/numbers.hpp"

namespace ipend::csv {

/// Reads the next line of `in` into `line` without its line end (LF or CRLF) and counts it in
/// `number` (the first line is 1); the first line loses a UTF-8 byte order mark. False at the end.
inline bool next_line(std::istream& in, std::string& line, long& number) {
  if (!std::getline(in, line)) return false;
  ++number;
  if (!line.empty() && line.back() == '\r') line.pop_back();
  if (number == 1 && line.rfind("\xEF\xBB\xBF", 0) == 0) line.erase(0, 3);
  return true;
}

/// Whether a line holds nothing but blanks (such lines are skipped).
inline bool blank(const std::string& line) {
  return line.find_first_not_of(" \t") == std::string::npos;
}

/// The comma-separated fields of one line, blanks around each removed ("a, b," has three fields,
/// the last empty).
inline std::vector<std::string> split(const std::string& line) {
  std::vector<std::string> fields;
  std::size_t start = 0;
  for (;;) {
    const std::size_t comma = line.find(',', start);
    const std::size_t end = comma == std::string::npos ? line.size() : comma;
    std::size_t a = start, b = end;
    while (a < b && (line[a] == ' ' || line[a] == '\t')) ++a;
    while (b > a && (line[b - 1] == ' ' || line[b - 1] == '\t')) --b;
    fields.push_back(line.substr(a, b - a));
    if (comma == std::string::npos) return fields;
    start = comma + 1;
  }
}

/// `text` for an error message: at most 64 bytes, control and non-ASCII bytes as \xNN.
inline std::string shown(const std::string& text) { return detail::shown(text); }

/// "file:line" of an error.
inline std::string where(const std::string& source, long line) {
  return source + ":" + std::to_string(line);
}

/// The number in `cell` (ipend::parse_number's syntax); throws InvalidArgument
/// "file:line: column: 'a' is not a number".
inline double number(const std::string& source, long line, const std::string& column,
                     const std::string& cell) {
  return parse_number(where(source, line) + ": " + column, cell);
}

/// Throws "file:line: expected 4 fields as in the header, got 3" unless `fields` has `count`.
inline void require_fields(const std::string& source, long line,
                           const std::vector<std::string>& fields, std::size_t count) {
  if (fields.size() != count)
    detail::fail(where(source, line), "expected " + std::to_string(count) +
                                          " fields as in the header, got " +
                                          std::to_string(fields.size()));
}

/// The fields joined by commas, at most `count` of them.
inline std::string join(const std::vector<std::string>& fields, std::size_t count) {
  std::string s;
  for (std::size_t i = 0; i < count && i < fields.size(); ++i) (s += i ? "," : "") += fields[i];
  return s;
}

}  // namespace ipend::csv
