// Small text helpers shared by the table readers (skeleton CSV, TRC).
#pragma once

#include <string>
#include <vector>

namespace sbmpd {

// Splits one line at `sep`; carriage returns are dropped (CRLF files read like LF ones).
inline std::vector<std::string> SplitLine(const std::string& line, char sep) {
  std::vector<std::string> cells;
  std::string cell;
  for (char c : line) {
    if (c == sep) {
      cells.push_back(cell);
      cell.clear();
    } else if (c != '\r') {
      cell += c;
    }
  }
  cells.push_back(cell);
  return cells;
}

// The number of cells SplitLine(line, sep) would return, without building them: readers check it
// first, so that a line of a million separators costs nothing but the count.
inline size_t CountCells(const std::string& line, char sep) {
  size_t n = 1;
  for (char c : line) n += c == sep;
  return n;
}

// Removes leading and trailing spaces, tabs and carriage returns.
inline std::string Trim(const std::string& s) {
  const size_t b = s.find_first_not_of(" \t\r"), e = s.find_last_not_of(" \t\r");
  return b == std::string::npos ? "" : s.substr(b, e - b + 1);
}

}  // namespace sbmpd
