// Small text helpers shared by the table readers (skeleton CSV, TRC) and the writers of long
// listings (`sbmpd matchpoints`' millions of cut lines).
#pragma once

#include <charconv>
#include <cstdio>
#include <cstring>
#include <string>
#include <string_view>
#include <system_error>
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
inline size_t CountCells(std::string_view line, char sep) {
  size_t n = 1;
  for (char c : line) n += c == sep;
  return n;
}

// A number as a message or a label shows it: printf's %g (6 significant digits).
inline std::string CompactNumber(double v) {
  char b[32];
  std::snprintf(b, sizeof b, "%g", v);
  return b;
}

// Removes leading and trailing spaces, tabs and carriage returns.
inline std::string Trim(const std::string& s) {
  const size_t b = s.find_first_not_of(" \t\r"), e = s.find_last_not_of(" \t\r");
  return b == std::string::npos ? "" : s.substr(b, e - b + 1);
}

// Trim without a copy: the view of `s` it would return.
inline std::string_view TrimView(std::string_view s) {
  const size_t b = s.find_first_not_of(" \t\r"), e = s.find_last_not_of(" \t\r");
  return b == std::string_view::npos ? std::string_view() : s.substr(b, e - b + 1);
}

// Writes `value` right-aligned in at least `width` characters at `p` (room for max(width, 20)
// characters): the text of printf's "%*lld". Returns the end.
inline char* WritePadded(char* p, long long value, int width) {
  char buf[32];
  const auto r = std::to_chars(buf, buf + sizeof buf, value);
  const int len = static_cast<int>(r.ptr - buf);
  for (int k = len; k < width; ++k) *p++ = ' ';
  std::memcpy(p, buf, static_cast<size_t>(len));
  return p + len;
}

// Appends `value` right-aligned in at least `width` characters: the text of printf's "%*lld".
inline void AppendPadded(std::string& out, long long value, int width) {
  char buf[64];
  if (width > 40) out.append(static_cast<size_t>(width - 40), ' '), width = 40;
  out.append(buf, WritePadded(buf, value, width));
}

// Writes `value` with `decimals` digits after the point into [p, end): the text of printf's
// "%.*f" (C++17 specifies std::to_chars' fixed form with a precision as printf's in the "C"
// locale, rounding included, but without the format string's parsing: a listing of millions of
// numbers writes several times faster). Returns the end, or nullptr when it does not fit.
inline char* WriteFixed(char* p, char* end, double value, int decimals) {
  const auto r = std::to_chars(p, end, value, std::chars_format::fixed, decimals);
  return r.ec == std::errc() ? r.ptr : nullptr;
}

// Appends `value` with `decimals` digits after the point: the text of printf's "%.*f" (WriteFixed;
// snprintf for numbers longer than its buffer).
inline void AppendFixed(std::string& out, double value, int decimals) {
  char buf[64];
  if (char* e = WriteFixed(buf, buf + sizeof buf, value, decimals)) {
    out.append(buf, e);
    return;
  }
  const int len = std::snprintf(nullptr, 0, "%.*f", decimals, value);
  std::string big(static_cast<size_t>(len) + 1, '\0');
  std::snprintf(big.data(), big.size(), "%.*f", decimals, value);
  out.append(big.data(), static_cast<size_t>(len));
}

}  // namespace sbmpd
