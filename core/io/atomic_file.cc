#include "core/io/atomic_file.h"

#include <unistd.h>

#include <atomic>
#include <cerrno>
#include <cstring>
#include <sstream>

#include "core/io/error.h"

namespace sbmpd {

std::filesystem::path TemporarySibling(const std::filesystem::path& path) {
  static std::atomic<int> counter{0};
  std::filesystem::path tmp = path;
  tmp += ".tmp-" + std::to_string(::getpid()) + "-" + std::to_string(counter++);
  return tmp;
}

AtomicFile::AtomicFile(const std::filesystem::path& path)
    : path_(path), tmp_path_(TemporarySibling(path)), guard_(tmp_path_) {
  const auto parent = path_.parent_path();
  if (!parent.empty() && !std::filesystem::is_directory(parent)) {
    throw Error(path_.string(), "output folder '" + parent.string() + "' does not exist");
  }
  stream_.open(tmp_path_, std::ios::binary | std::ios::trunc);
  if (!stream_) {
    throw Error(path_.string(), std::string("cannot write: ") + std::strerror(errno));
  }
}

AtomicFile::~AtomicFile() {
  if (!committed_) {
    stream_.close();
    std::error_code ec;
    std::filesystem::remove(tmp_path_, ec);
  }
}

void AtomicFile::Commit() {
  stream_.flush();
  const bool ok = static_cast<bool>(stream_);
  stream_.close();
  if (!ok) throw Error(path_.string(), "write failed (disk full?)");
  std::error_code ec;
  std::filesystem::rename(tmp_path_, path_, ec);
  if (ec) throw Error(path_.string(), "cannot rename temporary file into place: " + ec.message());
  committed_ = true;
  guard_.Release();
}

void WriteFileAtomic(const std::filesystem::path& path, const std::string& contents) {
  AtomicFile out(path);
  out.stream().write(contents.data(), static_cast<std::streamsize>(contents.size()));
  out.Commit();
}

}  // namespace sbmpd
