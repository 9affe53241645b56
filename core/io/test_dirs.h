// Scratch folders for unit tests: <tmp>/sbmpd_test_<pid>/<name>.
#pragma once

#include <unistd.h>

#include <filesystem>
#include <string>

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

}  // namespace sbmpd
