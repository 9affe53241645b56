// Atomic output files: written under a temporary name beside the target and renamed into place
// only when complete, so a failed command never leaves a partial or corrupt output file.
#pragma once

#include <filesystem>
#include <fstream>
#include <string>

#include "core/io/input_file.h"  // ReadFile, for the many readers that include this header
#include "core/io/interrupt.h"

namespace sbmpd {

// Usage:
//   AtomicFile out(path);          // opens "<path>.tmp-<pid>" for writing (binary)
//   out.stream() << ...;
//   out.Commit();                  // flush, check, rename onto path
// If Commit() is not reached (exception, early return, SIGINT / SIGTERM once main has called
// RemoveTemporariesOnInterrupt) the temporary file is removed.
class AtomicFile {
 public:
  explicit AtomicFile(const std::filesystem::path& path);
  ~AtomicFile();
  AtomicFile(const AtomicFile&) = delete;
  AtomicFile& operator=(const AtomicFile&) = delete;

  std::ostream& stream() { return stream_; }
  // Throws sbmpd::Error naming the target on a write or rename failure.
  void Commit();

 private:
  std::filesystem::path path_;
  std::filesystem::path tmp_path_;
  TemporaryGuard guard_;
  std::ofstream stream_;
  bool committed_ = false;
};

// Writes `contents` to `path` atomically.
void WriteFileAtomic(const std::filesystem::path& path, const std::string& contents);

// A fresh temporary path beside `path` (same folder, so rename is atomic).
std::filesystem::path TemporarySibling(const std::filesystem::path& path);

}  // namespace sbmpd
