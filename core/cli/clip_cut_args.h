// The options that graph, loops and compose share: which clips (skeleton CSVs or a clip set JSON)
// and the study config that says how cuts between them are searched (method.md section 7).
#pragma once

#include <string>
#include <vector>

#include <CLI/CLI.hpp>

#include "core/cli/config_args.h"
#include "core/matching/clip_set.h"
#include "core/matching/match_points.h"

namespace sbmpd::cli {

struct ClipCutArgs {
  // Adds CSV..., --clips, --config, --fps, -m/--window, -t/--threshold, --max-joint-m, --gate-weights,
  // --no-align and --joint-weights to `sub`.
  ClipCutArgs(CLI::App* sub, const std::string& csv_help, const std::string& clips_help) : config(sub) {
    sub->add_option("CSV", csvs, csv_help);
    sub->add_option("--clips", clips, clips_help);
    config.Bind("--fps", "triangulation.fps", "Frame rate of CSV clips");
    config.Bind("-m,--window", "similarity.window_m");
    config.Bind("--max-joint-m", "matching.max_mean_joint_m");
    config.Bind("--gate-weights", "matching.gate_joint_weights");
    config.Bind("-t,--threshold", "matching.threshold");
    config.BindFlag("--no-align", "similarity.align", false, "Compare raw world coordinates (ablation)");
    config.Bind("--joint-weights", "similarity.joint_weights");
  }

  ConfigArgs config;
  std::vector<std::string> csvs;
  std::string clips;

  ClipSet Load(const StudyConfig& c) const { return LoadClips(csvs, clips, c.triangulation.fps); }
};

}  // namespace sbmpd::cli
