// Interrupt safety for outputs: the temporaries a command is writing (AtomicFile, OutputSet) are
// registered while they exist, and a SIGINT / SIGTERM / SIGHUP removes them before the process
// dies, so a Ctrl-C leaves neither a partial output nor a stray "*.tmp-<pid>-<n>" file. (A SIGKILL
// cannot be caught: its temporaries are removed by the next run in that folder,
// RemoveStaleTemporaries in output_set.h.)
#pragma once

#include <atomic>
#include <filesystem>

namespace sbmpd {

// Installs the handlers (once; later calls do nothing). The handler unlinks every registered
// temporary, then re-raises the signal with its default action, so the exit status still says
// which signal ended the process (130 for Ctrl-C in a shell).
void RemoveTemporariesOnInterrupt();

// Cooperative interruption of long computations (the streaming comparison): while a guard lives,
// the first SIGINT / SIGTERM / SIGHUP only sets InterruptRequested(); the computation checks it,
// stops and throws, so the unwinding removes every staged output, and main then ends the process
// by that signal (EndByPendingInterrupt). A second signal removes the temporaries and ends it at
// once. Guards nest; requires RemoveTemporariesOnInterrupt (else signals keep their defaults).
class CooperativeInterrupt {
 public:
  CooperativeInterrupt();
  ~CooperativeInterrupt();
  CooperativeInterrupt(const CooperativeInterrupt&) = delete;
  CooperativeInterrupt& operator=(const CooperativeInterrupt&) = delete;
};

// Set by the first signal inside a CooperativeInterrupt.
std::atomic<bool>& InterruptRequested();

// When an interrupt was requested: removes the registered temporaries, restores the signal's
// default action and raises it, so the process ends by that signal. Otherwise returns.
void EndByPendingInterrupt();

// Registers `path` as a temporary of this process for as long as the guard lives (or until
// Release). Paths beyond the registry's capacity (kMaxTemporaries, or longer than PATH_MAX) are
// not registered: they are then left for RemoveStaleTemporaries.
class TemporaryGuard {
 public:
  static constexpr int kMaxTemporaries = 256;
  explicit TemporaryGuard(const std::filesystem::path& path);
  ~TemporaryGuard() { Release(); }
  TemporaryGuard(const TemporaryGuard&) = delete;
  TemporaryGuard& operator=(const TemporaryGuard&) = delete;
  // The file was renamed into place or removed: the handler no longer touches it.
  void Release();
  bool registered() const { return slot_ >= 0; }

 private:
  int slot_ = -1;
};

// How many temporaries are registered now (for tests).
int RegisteredTemporaries();

}  // namespace sbmpd
