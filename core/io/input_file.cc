#include "core/io/input_file.h"

#include <fcntl.h>
#include <poll.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cstdio>
#include <cstring>
#include <vector>

#include "core/io/error.h"
#include "core/io/limits.h"

namespace sbmpd {

std::string ByteSize(int64_t bytes) {
  char buf[32];
  if (bytes >= (int64_t{1} << 30)) std::snprintf(buf, sizeof buf, "%.3g GiB", bytes / double(int64_t{1} << 30));
  else if (bytes >= (int64_t{1} << 20)) std::snprintf(buf, sizeof buf, "%.3g MiB", bytes / double(1 << 20));
  else if (bytes >= 1024) std::snprintf(buf, sizeof buf, "%.3g KiB", bytes / 1024.0);
  else std::snprintf(buf, sizeof buf, "%lld bytes", static_cast<long long>(bytes));
  return buf;
}

InputFile::InputFile(const std::filesystem::path& path) : name_(path.string()) {
  fd_ = ::open(path.c_str(), O_RDONLY | O_CLOEXEC | O_NONBLOCK);
  if (fd_ < 0) throw Error(name_, std::string("cannot read: ") + std::strerror(errno));
  struct stat st {};
  if (::fstat(fd_, &st) != 0) {
    const int e = errno;
    ::close(fd_);
    throw Error(name_, std::string("cannot read: ") + std::strerror(e));
  }
  if (S_ISDIR(st.st_mode)) {
    ::close(fd_);
    throw Error(name_, "is a folder, expected a file");
  }
  // O_NONBLOCK only so that opening a FIFO without a writer cannot hang; reads block again.
  const int flags = ::fcntl(fd_, F_GETFL);
  if (flags >= 0) ::fcntl(fd_, F_SETFL, flags & ~O_NONBLOCK);
  regular_ = S_ISREG(st.st_mode);
  size_ = regular_ ? static_cast<int64_t>(st.st_size) : -1;
  fifo_waiting_ = S_ISFIFO(st.st_mode);
}

InputFile::~InputFile() {
  if (fd_ >= 0) ::close(fd_);
}

size_t InputFile::Read(char* dst, size_t n) {
  if (fifo_waiting_) {
    // Opened without a writer (O_NONBLOCK, so the open itself cannot hang), a FIFO reads as empty
    // at once: wait, bounded, for a writer's first bytes (or its close) before the first read.
    fifo_waiting_ = false;
    pollfd p{fd_, POLLIN, 0};
    int r;
    do r = ::poll(&p, 1, kFifoWriterWaitSeconds * 1000); while (r < 0 && errno == EINTR);
    if (r == 0) {
      throw Error(name_, "a FIFO that no writer opened within " + std::to_string(kFifoWriterWaitSeconds) +
                             " s (docs/limits.md)");
    }
  }
  size_t got = 0;
  while (got < n) {
    const ssize_t r = ::read(fd_, dst + got, n - got);
    if (r < 0) {
      if (errno == EINTR) continue;
      throw Error(name_, std::string("read failed: ") + std::strerror(errno));
    }
    if (r == 0) break;
    got += static_cast<size_t>(r);
  }
  position_ += static_cast<int64_t>(got);
  return got;
}

void InputFile::ReadExactly(char* dst, size_t n, const char* what) {
  if (Read(dst, n) != n) throw Error(name_, std::string("truncated (") + what + ")");
}

std::string InputFile::ReadRest(int64_t max_bytes) {
  const int64_t limit = regular_ ? max_bytes : std::min(max_bytes, kMaxStreamBytes);
  auto too_big = [&](const std::string& what) {
    return Error(name_, what + " the " + ByteSize(limit) + " limit for this input (docs/limits.md)");
  };
  std::string out;
  if (regular_) {
    const int64_t rest = size_ - position_;
    if (rest > limit) throw too_big("is " + ByteSize(rest) + ", more than");
    out.resize(static_cast<size_t>(std::max<int64_t>(rest, 0)));
    out.resize(Read(out.data(), out.size()));
    // A file that grew while being read is read no further than its size at open: the check
    // above stays true.
    return out;
  }
  std::vector<char> chunk(1 << 16);
  for (;;) {
    const size_t got = Read(chunk.data(), chunk.size());
    if (got == 0) break;
    if (static_cast<int64_t>(out.size() + got) > limit) throw too_big("is a stream longer than");
    out.append(chunk.data(), got);
  }
  return out;
}

std::string ReadFile(const std::filesystem::path& path, int64_t max_bytes) {
  InputFile in(path);
  return in.ReadRest(max_bytes);
}

}  // namespace sbmpd
