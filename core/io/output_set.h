// All-or-nothing outputs for a command that writes several files: each output is first written
// under a temporary name in its own folder ("<name>.tmp-<pid>-<n>", as AtomicFile), and only when
// every one is complete are they renamed into place; if the command fails first (an exception,
// an early return) every staged file is removed, so no output of a failing run stays behind.
// Also refuses an output that would overwrite one of the command's inputs, and removes the
// temporaries that killed runs (SIGKILL, power loss) left behind; an interrupt (SIGINT, SIGTERM)
// removes this run's own (interrupt.h).
#pragma once

#include <filesystem>
#include <memory>
#include <set>
#include <string>
#include <utility>
#include <vector>

#include "core/io/interrupt.h"

namespace sbmpd {

// True when `a` and `b` name the same file: std::filesystem::equivalent when both exist (hard
// links, symbolic links, "./x" vs "x"), else their weakly_canonical forms compared.
bool SamePath(const std::filesystem::path& a, const std::filesystem::path& b);

// Creates `folder` and its parents; throws sbmpd::Error("<folder>: cannot create the output
// folder: <reason>") instead of std::filesystem::filesystem_error (no permission, a file in the
// way, a read-only disk).
void EnsureOutputFolder(const std::filesystem::path& folder);

// Removes the temporaries ("<name>.tmp-<pid>-<n>[...]", see TemporarySibling) in `folder` whose
// process <pid> no longer runs, files and folder outputs being built (sbmpd synth); returns how many. Files of live processes (this one included)
// and anything not named so are left alone; errors are ignored (best effort).
int RemoveStaleTemporaries(const std::filesystem::path& folder);

// Usage:
//   OutputSet out({calibration_path, keypoint_folder});   // the command's inputs
//   WriteNpy(out.Stage(matrix_path), ...);                // any writer, to the staged path
//   out.Write(summary_path, json_text);                   // or contents directly
//   out.Commit();                                         // all renamed into place
class OutputSet {
 public:
  explicit OutputSet(std::vector<std::filesystem::path> inputs = {});
  ~OutputSet();
  OutputSet(const OutputSet&) = delete;
  OutputSet& operator=(const OutputSet&) = delete;

  // One more path the command reads (an output equal to it is refused).
  void AddInput(const std::filesystem::path& input);
  // Registers `final_path` and returns the temporary path to write it to. Throws sbmpd::Error
  // naming `final_path` when it equals an input or an earlier output of this set, is a folder,
  // or its folder does not exist. The first output in a folder removes that folder's stale
  // temporaries (RemoveStaleTemporaries).
  std::filesystem::path Stage(const std::filesystem::path& final_path);
  // Stage + write `contents`.
  void Write(const std::filesystem::path& final_path, const std::string& contents);
  // Renames every staged file onto its final path, in Stage order; throws (renaming nothing) when
  // an interrupt was requested (interrupt.h). Throws sbmpd::Error naming the
  // file when a staged file is missing (never written) or a rename fails; the files not renamed
  // yet are removed. Calling it twice is an error.
  void Commit();
  // The final paths registered so far.
  std::vector<std::filesystem::path> outputs() const;

 private:
  std::vector<std::filesystem::path> inputs_;
  std::vector<std::pair<std::filesystem::path, std::filesystem::path>> staged_;  // (final, temporary)
  std::vector<std::unique_ptr<TemporaryGuard>> guards_;  // one per staged_: removed on SIGINT / SIGTERM
  std::set<std::filesystem::path> cleaned_folders_;
  size_t renamed_ = 0;
  bool committed_ = false;
};

}  // namespace sbmpd
