// The options that graph, loops and compose share: which clips (skeleton CSVs or a clip set JSON)
// and how cuts between them are searched (method.md section 7).
#pragma once

#include <string>
#include <vector>

#include <CLI/CLI.hpp>

#include "core/matching/clip_set.h"
#include "core/matching/match_points.h"

namespace sbmpd::cli {

struct ClipCutArgs {
  std::vector<std::string> csvs;
  std::string clips;
  double fps = 30;
  int window = 2;
  double threshold = 0.3, max_joint = 0;

  ClipSet Load() const { return LoadClips(csvs, clips, fps); }
  CutSearchOptions Search() const {
    CutSearchOptions co;
    co.window_m = window;
    co.threshold = threshold;
    co.max_mean_joint_distance_m = max_joint;
    return co;
  }
};

// Adds CSV..., --clips, --fps, -m/--window, --max-joint-m and -t/--threshold to `sub`.
inline void AddClipCutArgs(CLI::App* sub, ClipCutArgs& a, const std::string& csv_help, const std::string& clips_help) {
  sub->add_option("CSV", a.csvs, csv_help);
  sub->add_option("--clips", a.clips, clips_help);
  sub->add_option("--fps", a.fps, "Frame rate of CSV clips")->capture_default_str()->check(CLI::PositiveNumber);
  sub->add_option("-m,--window", a.window, "Temporal filter half-width m")->capture_default_str()->check(CLI::Range(0, 1000));
  sub->add_option("--max-joint-m", a.max_joint, "Also require the mean joint distance S'/25 below this (metres; 0 = off)")
      ->capture_default_str()->check(CLI::NonNegativeNumber);
  sub->add_option("-t,--threshold", a.threshold, "Cut threshold on the normalised score")->capture_default_str()->check(CLI::Range(0.0, 1.0));
}

}  // namespace sbmpd::cli
