// What `sbmpd similarity` and `sbmpd matchpoints` share for the streaming path
// (core/pipeline/streaming.h, docs/streaming.md): the --memory budget, --quiet, Ctrl-C.
#pragma once

#include <atomic>
#include <csignal>
#include <string>

#include <CLI/CLI.hpp>

#include "core/pipeline/streaming.h"

namespace sbmpd::cli {

// Set by SIGINT / SIGTERM while a StreamingInterrupt lives; the streaming path checks it per tile
// and stops with sbmpd::Error("interrupted"), so every staged output is removed (OutputSet).
inline std::atomic<bool>& InterruptFlag() {
  static std::atomic<bool> flag{false};
  return flag;
}

class StreamingInterrupt {
 public:
  StreamingInterrupt() {
    InterruptFlag() = false;
    old_int_ = std::signal(SIGINT, &Handle);
    old_term_ = std::signal(SIGTERM, &Handle);
  }
  ~StreamingInterrupt() {
    std::signal(SIGINT, old_int_);
    std::signal(SIGTERM, old_term_);
  }
  StreamingInterrupt(const StreamingInterrupt&) = delete;
  StreamingInterrupt& operator=(const StreamingInterrupt&) = delete;

 private:
  static void Handle(int sig) {
    if (InterruptFlag().exchange(true)) {  // a second signal: stop at once
      std::signal(sig, SIG_DFL);
      std::raise(sig);
    }
  }
  using Handler = void (*)(int);
  Handler old_int_ = SIG_DFL, old_term_ = SIG_DFL;
};

struct StreamingArgs {
  std::string memory = "2G";
  bool quiet = false;

  void Bind(CLI::App* sub) {
    sub->add_option("--memory", memory,
                    "Memory budget of the comparison (tiles, candidates; e.g. 512M, 2G): peak memory stays "
                    "bounded whatever the length (docs/streaming.md)")
        ->capture_default_str();
    sub->add_flag("-q,--quiet", quiet, "No progress lines on stderr");
  }
  // The options for a run (the budget parsed: a bad one is a one-line error).
  StreamingOptions Options(const std::string& label, bool progress) const {
    StreamingOptions o;
    o.memory_bytes = ParseMemorySize(memory, "--memory");
    o.progress = progress && !quiet;
    o.progress_label = label;
    o.cancel = &InterruptFlag();
    return o;
  }
};

}  // namespace sbmpd::cli
