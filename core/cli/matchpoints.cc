// sbmpd matchpoints: candidate cuts between two skeleton sequences (method.md section 7).
#include <cmath>
#include <cstdio>
#include <memory>

#include <nlohmann/json.hpp>

#include "core/cli/command.h"
#include "core/io/error.h"
#include "core/matching/clip_set.h"
#include "core/matching/match_points.h"
#include "core/similarity/distance_matrix.h"
#include "core/similarity/heatmap.h"
#include "core/similarity/temporal_filter.h"
#include "core/skeleton/skeleton.h"

namespace sbmpd::cli {
namespace {

struct Options {
  std::string a, b, heatmap, clips;
  int window = 2;
  double threshold = 0.3, max_joint = 0;
  bool json = false, no_align = false;
};

nlohmann::json FrameNumber(const SkeletonSequence& s, int64_t row) {
  return row < static_cast<int64_t>(s.frame_numbers.size()) ? nlohmann::json(s.frame_numbers[row]) : nlohmann::json();
}

int Run(const Options& o) {
  const SkeletonSequence a = ReadSkeletonCsv(o.a);
  const bool same_clip = o.b.empty();
  SkeletonSequence b_storage;
  if (!same_clip) b_storage = ReadSkeletonCsv(o.b);
  const SkeletonSequence& b = same_clip ? a : b_storage;
  if (!o.clips.empty() && !same_clip) throw Error(o.clips, "--clips describes A's concatenated clips: give A only");
  DistanceOptions dopt;
  dopt.align = !o.no_align;
  const MatrixRM S = DistanceMatrix(a.poses, same_clip ? a.poses : b.poses, dopt);

  nlohmann::json cuts = nlohmann::json::array();
  MatrixRM filtered;
  double max_value = 0;
  ClipSet layout;
  std::vector<int64_t> offset;
  if (o.clips.empty()) {
    filtered = TemporalFilter(S, o.window);
    const MatrixRM normalized = NormalizeByMax(filtered, &max_value);
    MatchPointOptions mo;
    mo.window_m = o.window;
    mo.threshold = o.threshold;
    mo.same_clip = same_clip;
    for (const Cut& c : FindMatchPoints(normalized, mo)) {
      if (!PassesMeanJointDistance(filtered(c.from, c.to), o.max_joint)) continue;
      cuts.push_back({{"from", c.from}, {"to", c.to}, {"cost", c.cost}, {"distance_m", filtered(c.from, c.to)},
                      {"from_frame_number", FrameNumber(a, c.from)}, {"to_frame_number", FrameNumber(b, c.to)}});
    }
  } else {
    layout = ReadClipSet(o.clips, false);
    std::vector<int64_t> frames;
    offset.push_back(0);
    for (const Clip& c : layout.clips) {
      frames.push_back(c.frames);
      offset.push_back(offset.back() + c.frames);
    }
    if (offset.back() != static_cast<int64_t>(a.size()))
      throw Error(o.clips, "the clips hold " + std::to_string(offset.back()) + " frames but " + o.a + " has " +
                               std::to_string(a.size()));
    CutSearchOptions co;
    co.window_m = o.window;
    co.threshold = o.threshold;
    co.max_mean_joint_distance_m = o.max_joint;
    const CutSearchResult r = FindCutsInConcatenation(S, frames, co, &filtered);
    max_value = r.max_filtered_distance_m;
    for (const ClipCut& c : r.cuts) {
      const int64_t from = offset[c.from_clip] + c.from_frame, to = offset[c.to_clip] + c.to_frame;
      cuts.push_back({{"from", from}, {"to", to}, {"cost", c.cost}, {"distance_m", c.distance_m},
                      {"from_frame_number", FrameNumber(a, from)}, {"to_frame_number", FrameNumber(a, to)},
                      {"from_clip", layout.clips[c.from_clip].name}, {"from_clip_frame", c.from_frame},
                      {"to_clip", layout.clips[c.to_clip].name}, {"to_clip_frame", c.to_frame}});
    }
  }
  if (!o.heatmap.empty()) {
    MatrixRM normalized = max_value > 0 ? MatrixRM(filtered / max_value) : filtered;
    HeatmapMarks marks;
    for (const auto& c : cuts) marks.points.emplace_back(c["from"].get<int64_t>(), c["to"].get<int64_t>());
    WriteHeatmapPng(o.heatmap, normalized, o.threshold, marks);
  }
  if (o.json) {
    nlohmann::json j = {{"format", "sbmpd-matchpoints"}, {"version", 1}, {"a", o.a},
                        {"b", same_clip ? nlohmann::json() : nlohmann::json(o.b)},
                        {"rows", S.rows()}, {"cols", S.cols()}, {"window_m", o.window},
                        {"threshold", o.threshold},
                        {"max_mean_joint_distance_m", o.max_joint > 0 ? nlohmann::json(o.max_joint) : nlohmann::json()},
                        {"align", !o.no_align}, {"same_clip", same_clip},
                        {"band", same_clip ? nlohmann::json(2 * o.window) : nlohmann::json()},
                        {"normalization", o.clips.empty() ? "max of S' over the A-B matrix"
                                                          : "max of S' over all clip blocks"},
                        {"max_filtered_distance_m", max_value}, {"cuts", cuts}};
    if (!o.clips.empty()) {
      nlohmann::json jl = nlohmann::json::array();
      for (size_t c = 0; c < layout.clips.size(); ++c)
        jl.push_back({{"name", layout.clips[c].name}, {"first_row", offset[c]}, {"frames", layout.clips[c].frames}});
      j["clips"] = jl;
    }
    PrintJson(j.dump(2));
  } else {
    std::printf("matchpoints: %zu cuts, %lld x %lld frames, window m = %d, threshold %.3g, max S' %.4f m%s\n",
                cuts.size(), static_cast<long long>(S.rows()), static_cast<long long>(S.cols()), o.window,
                o.threshold, max_value, same_clip ? " (same clip: |i - j| > 2m)" : "");
    for (const auto& c : cuts)
      std::printf("  %6lld -> %6lld  cost %.4f\n", static_cast<long long>(c["from"].get<int64_t>()),
                  static_cast<long long>(c["to"].get<int64_t>()), c["cost"].get<double>());
  }
  return 0;
}

const CommandRegistrar reg("matchpoints", "Candidate cuts A[i] -> B[j]: true local minima of the normalised filtered score",
  [](CLI::App* sub) -> Runner {
    auto o = std::make_shared<Options>();
    sub->footer(
        "A cut A[i] -> B[j] plays A up to frame i, then B from frame j + 1; its cost is S'(i, j) / max S'.\n"
        "Frame indices are 0-based CSV rows. Cuts are the local minima of the normalised S' in a\n"
        "(2m+1) x (2m+1) neighbourhood, strictly below the threshold; a flat basin gives one cut.\n"
        "A against itself (B omitted): no cut with |i - j| <= 2m. --json: docs/formats.md \"Match points\".");
    sub->add_option("A", o->a, "Skeleton CSV (rows: the clip cut from)")->required();
    sub->add_option("B", o->b, "Skeleton CSV (columns: the clip cut to); A itself when omitted");
    sub->add_option("-m,--window", o->window, "Temporal filter half-width m; the neighbourhood is (2m+1)^2")
        ->capture_default_str()->check(CLI::Range(0, 1000));
    sub->add_option("-t,--threshold", o->threshold, "Keep minima below this normalised score")
        ->capture_default_str()->check(CLI::Range(0.0, 1.0));
    sub->add_option("--max-joint-m", o->max_joint,
                    "Also require the mean joint distance S'/25 below this (metres; 0 = off): an absolute "
                    "criterion, unlike the normalised threshold")->capture_default_str()->check(CLI::NonNegativeNumber);
    sub->add_option("--clips", o->clips,
                    "A is several clips concatenated: a clip set JSON giving their names and frame counts in order "
                    "(blocks are filtered and searched separately; the band applies within each clip)");
    sub->add_option("--heatmap", o->heatmap, "Write a heatmap PNG of the normalised score with the cuts circled");
    sub->add_flag("--no-align", o->no_align, "Compare raw world coordinates (ablation)");
    sub->add_flag("--json", o->json, "Print the cuts as JSON (stable; see docs)");
    return [o] { return Run(*o); };
  });

}  // namespace
}  // namespace sbmpd::cli
