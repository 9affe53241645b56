// Helpers of the unit tests: scratch folders (<tmp>/sbmpd_test_<pid>/<name>), the source tree, and
// the message of an expected error.
#pragma once

#include <unistd.h>

#include <filesystem>
#include <functional>
#include <string>

#include "core/io/error.h"

namespace sbmpd {

// The source tree (the unit-test binary is compiled with SBMPD_SOURCE_DIR, core/CMakeLists.txt),
// independent of how the compiler spells __FILE__ (ccache rewrites it relative to the build folder).
inline std::filesystem::path SourceDir() { return SBMPD_SOURCE_DIR; }

// The folder, created if missing (its contents are kept).
inline std::filesystem::path TestDir(const std::string& name) {
  const auto d = std::filesystem::temp_directory_path() / ("sbmpd_test_" + std::to_string(::getpid())) / name;
  std::filesystem::create_directories(d);
  return d;
}

// The folder, emptied first.
inline std::filesystem::path FreshTestDir(const std::string& name) {
  const auto d = TestDir(name);
  std::filesystem::remove_all(d);
  std::filesystem::create_directories(d);
  return d;
}

// The message of the sbmpd::Error that `f` throws, or "" when it throws none.
inline std::string ErrorOf(const std::function<void()>& f) {
  try {
    f();
  } catch (const Error& e) {
    return e.what();
  }
  return "";
}

}  // namespace sbmpd
