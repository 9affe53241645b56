// What `sbmpd similarity`, `matchpoints`, `graph`, `loops` and `compose` share for the streaming path
// (core/pipeline/streaming.h, docs/streaming.md): the --memory budget, --quiet, --no-prune, Ctrl-C.
#pragma once

#include <string>

#include <CLI/CLI.hpp>

#include "core/io/interrupt.h"
#include "core/pipeline/streaming.h"

namespace sbmpd::cli {

// Ctrl-C during a comparison: a CooperativeInterrupt (core/io/interrupt.h) makes the first
// SIGINT / SIGTERM set InterruptRequested(); the streaming path checks it per tile and stops with
// sbmpd::Error("interrupted"), so every staged output is removed (OutputSet), and main ends the
// process by the signal. A second signal ends it at once. similarity.cc, matchpoints.cc and
// ClipCutArgs::FindCuts (clip_cut_args.h) hold a CooperativeInterrupt while they compare.

struct StreamingArgs {
  std::string memory = "2G";
  bool quiet = false;
  bool no_prune = false;
  int64_t tile = 0;

  void Bind(CLI::App* sub) {
    sub->add_option("--memory", memory,
                    "Memory budget of the comparison (tiles, candidates; e.g. 512M, 2G): peak memory stays "
                    "bounded whatever the length (docs/streaming.md)")
        ->capture_default_str();
    sub->add_flag("-q,--quiet", quiet, "No progress lines on stderr");
    sub->add_option("--tile", tile,
                    "Tile side in frames (0: from the budget, at most 512); smaller tiles let the pruning skip "
                    "finer, at the cost of more halo (docs/streaming.md)")
        ->check(CLI::Range(int64_t{0}, int64_t{1} << 20))
        ->capture_default_str();
    sub->add_flag("--no-prune", no_prune,
                  "Compute every tile: no exact pruning by the distance's bounds (the same cuts, slower; "
                  "docs/streaming.md \"Pruning\")");
  }
  // The options for a run (the budget parsed: a bad one is a one-line error).
  StreamingOptions Options(const std::string& label, bool progress) const {
    StreamingOptions o;
    o.memory_bytes = ParseMemorySize(memory, "--memory");
    o.progress = progress && !quiet;
    o.progress_label = label;
    o.prune = !no_prune;
    o.tile = tile;
    o.cancel = &InterruptRequested();
    return o;
  }
};

}  // namespace sbmpd::cli
