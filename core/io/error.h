// Errors that reach the user: one line naming the file (or option) and the problem.
#pragma once

#include <stdexcept>
#include <string>
#include <string_view>

namespace sbmpd {

// `text` made safe to print on one line: valid UTF-8 is kept; control characters (newline, tab,
// escape, ...) become \n, \t or \xNN, and bytes that are not valid UTF-8 become \xNN. When
// `max_chars` > 0 the result is cut to about that many bytes and ends in "...".
std::string Printable(std::string_view text, size_t max_chars = 0);

// Printable(text, max_chars) in single quotes: how a message shows bytes it read from a file
// (a cell, a name) so that a binary or huge file never floods the terminal.
std::string Quoted(std::string_view text, size_t max_chars = 60);

// True when `text` is valid UTF-8 (what a JSON string must be).
bool IsValidUtf8(std::string_view text);

// An error in the user's input or environment. what() is the full one-line message the CLI
// prints, e.g. "calib.toml: camera 'cam_03': matrix must be 3x3"; every part is passed through
// Printable, so a message is always one line of printable characters.
class Error : public std::runtime_error {
 public:
  explicit Error(const std::string& message) : std::runtime_error(Printable(message, 2000)) {}
  // "<path>: <problem>"
  Error(const std::string& path, const std::string& problem)
      : std::runtime_error(Printable(path, 500) + ": " + Printable(problem, 1500)) {}
};

}  // namespace sbmpd
