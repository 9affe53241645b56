#include "core/io/output_set.h"

#include <signal.h>
#include <unistd.h>

#include <cerrno>
#include <cstdlib>

#include "core/io/atomic_file.h"
#include "core/io/error.h"

namespace sbmpd {
namespace fs = std::filesystem;

namespace {

// The pid in a temporary's name "<name>.tmp-<pid>-<n>" (optionally followed by another
// ".tmp-..." when a staged file was itself written atomically), or -1.
long TemporaryPid(const std::string& name) {
  const size_t at = name.find(".tmp-");
  if (at == std::string::npos || at == 0) return -1;
  size_t p = at + 5, b = p;
  while (p < name.size() && name[p] >= '0' && name[p] <= '9') ++p;
  if (p == b || p - b > 9 || p >= name.size() || name[p] != '-') return -1;
  const long pid = std::strtol(name.c_str() + b, nullptr, 10);
  size_t q = ++p;
  while (q < name.size() && name[q] >= '0' && name[q] <= '9') ++q;
  if (q == p) return -1;
  if (q != name.size() && name.compare(q, 5, ".tmp-") != 0) return -1;
  return pid;
}

fs::path Folder(const fs::path& file) {
  const fs::path parent = file.parent_path();
  return parent.empty() ? fs::path(".") : parent;
}

}  // namespace

bool SamePath(const fs::path& a, const fs::path& b) {
  std::error_code ec;
  if (fs::exists(a, ec) && fs::exists(b, ec)) {
    const bool same = fs::equivalent(a, b, ec);
    if (!ec) return same;
  }
  const fs::path ca = fs::weakly_canonical(a, ec);
  if (ec) return a.lexically_normal() == b.lexically_normal();
  const fs::path cb = fs::weakly_canonical(b, ec);
  if (ec) return a.lexically_normal() == b.lexically_normal();
  return ca == cb;
}

void EnsureOutputFolder(const fs::path& folder) {
  if (folder.empty()) return;
  std::error_code ec;
  fs::create_directories(folder, ec);
  if (ec) throw Error(folder.string(), "cannot create the output folder: " + ec.message());
  if (!fs::is_directory(folder, ec)) throw Error(folder.string(), "cannot create the output folder: a file is in the way");
}

int RemoveStaleTemporaries(const fs::path& folder) {
  int removed = 0;
  std::error_code ec;
  fs::directory_iterator it(folder, ec);
  if (ec) return 0;
  for (const fs::directory_iterator end; it != end; it.increment(ec)) {
    if (ec) break;
    const long pid = TemporaryPid(it->path().filename().string());
    if (pid <= 0 || pid == static_cast<long>(::getpid())) continue;
    if (::kill(static_cast<pid_t>(pid), 0) == 0 || errno != ESRCH) continue;  // alive (or not ours to judge)
    std::error_code type_ec;
    const bool file = it->is_regular_file(type_ec) && !type_ec;
    const bool folder = !file && it->is_directory(type_ec) && !type_ec && !it->is_symlink(type_ec);
    std::error_code rm;
    if (file && fs::remove(it->path(), rm)) ++removed;
    if (folder && fs::remove_all(it->path(), rm) > 0 && !rm) ++removed;  // a folder output (synth)
  }
  return removed;
}

OutputSet::OutputSet(std::vector<fs::path> inputs) : inputs_(std::move(inputs)) {}

OutputSet::~OutputSet() {
  for (size_t i = renamed_; i < staged_.size(); ++i) {
    std::error_code ec;
    fs::remove(staged_[i].second, ec);
  }
}

void OutputSet::AddInput(const fs::path& input) { inputs_.push_back(input); }

fs::path OutputSet::Stage(const fs::path& final_path) {
  if (committed_) throw Error(final_path.string(), "output staged after the outputs were committed");
  const std::string name = final_path.string();
  for (const fs::path& in : inputs_)
    if (SamePath(final_path, in)) throw Error(name, "the output would overwrite an input of this command: choose another output path");
  for (const auto& [out, tmp] : staged_)
    if (SamePath(final_path, out)) throw Error(name, "given as two outputs of this command");
  const fs::path folder = Folder(final_path);
  std::error_code ec;
  if (!fs::is_directory(folder, ec)) throw Error(name, "output folder '" + folder.string() + "' does not exist");
  if (fs::is_directory(final_path, ec)) throw Error(name, "is a folder, expected a file name");
  if (::access(folder.c_str(), W_OK) != 0) throw Error(name, "cannot write into the folder '" + folder.string() + "'");
  if (cleaned_folders_.insert(folder).second) RemoveStaleTemporaries(folder);
  staged_.emplace_back(final_path, TemporarySibling(final_path));
  guards_.push_back(std::make_unique<TemporaryGuard>(staged_.back().second));
  return staged_.back().second;
}

void OutputSet::Write(const fs::path& final_path, const std::string& contents) {
  WriteFileAtomic(Stage(final_path), contents);
}

void OutputSet::Commit() {
  if (committed_) throw Error("outputs", "committed twice");
  // Ctrl-C while the outputs were being computed (interrupt.h): none is renamed into place.
  if (InterruptRequested().load() && !staged_.empty()) throw Error(staged_.front().first.string(), "interrupted: no output written");
  committed_ = true;
  std::error_code ec;
  for (const auto& [out, tmp] : staged_)
    if (!fs::is_regular_file(tmp, ec)) throw Error(out.string(), "output was staged but never written");
  for (; renamed_ < staged_.size(); ++renamed_) {
    const auto& [out, tmp] = staged_[renamed_];
    fs::rename(tmp, out, ec);
    if (ec) throw Error(out.string(), "cannot rename the finished output into place: " + ec.message());
    guards_[renamed_]->Release();
  }
}

std::vector<fs::path> OutputSet::outputs() const {
  std::vector<fs::path> out;
  for (const auto& [final_path, tmp] : staged_) out.push_back(final_path);
  return out;
}

}  // namespace sbmpd
