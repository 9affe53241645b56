// Errors that reach the user: one line naming the file (or option) and the problem.
#pragma once

#include <stdexcept>
#include <string>

namespace sbmpd {

// An error in the user's input or environment. what() is the full one-line message the CLI
// prints, e.g. "calib.toml: camera 'cam_03': matrix must be 3x3".
class Error : public std::runtime_error {
 public:
  explicit Error(const std::string& message) : std::runtime_error(message) {}
  // "<path>: <problem>"
  Error(const std::string& path, const std::string& problem)
      : std::runtime_error(path + ": " + problem) {}
};

}  // namespace sbmpd
