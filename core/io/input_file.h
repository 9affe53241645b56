// Reading input files within documented limits (core/io/limits.h, docs/limits.md): a regular
// file's size is checked before anything is allocated; anything else (a pipe, /dev/zero) is read
// with a cap, so an endless stream ends in an error instead of a hang.
#pragma once

#include <cstdint>
#include <filesystem>
#include <string>

#include "core/io/limits.h"

namespace sbmpd {

// An open input file. Throws sbmpd::Error naming the path when it cannot be opened or is a folder.
class InputFile {
 public:
  explicit InputFile(const std::filesystem::path& path);
  ~InputFile();
  InputFile(const InputFile&) = delete;
  InputFile& operator=(const InputFile&) = delete;

  bool regular() const { return regular_; }
  // The size of a regular file (-1 for a stream).
  int64_t size() const { return size_; }
  // Reads up to `n` bytes into `dst`; returns how many (fewer only at the end of the file).
  size_t Read(char* dst, size_t n);
  // Reads exactly `n` bytes or throws "<path>: truncated (<what>)".
  void ReadExactly(char* dst, size_t n, const char* what);
  // The rest of the file, at most `max_bytes` (and kMaxStreamBytes for a stream); throws
  // "<path>: larger than the N-byte limit" beyond.
  std::string ReadRest(int64_t max_bytes);
  const std::string& name() const { return name_; }

 private:
  std::string name_;
  int fd_ = -1;
  bool regular_ = false;
  bool fifo_waiting_ = false;  // a FIFO not read from yet: the first read waits for a writer
  int64_t size_ = -1, position_ = 0;
};

// Reads a whole file of at most `max_bytes` (see InputFile::ReadRest).
std::string ReadFile(const std::filesystem::path& path, int64_t max_bytes = kMaxTextFileBytes);

// "12.3 MiB" style size for messages.
std::string ByteSize(int64_t bytes);

}  // namespace sbmpd
