// sbmpd similarity: skeleton CSV(s) -> filtered frame distance matrix (method.md 4-5).
#include <cstdio>
#include <memory>

#include <nlohmann/json.hpp>

#include "core/cli/command.h"
#include "core/io/output_set.h"
#include "core/cli/config_args.h"
#include "core/io/error.h"
#include "core/io/npy.h"
#include "core/pipeline/compare.h"
#include "core/pipeline/options.h"
#include "core/similarity/joint_weights.h"
#include "core/similarity/heatmap.h"
#include "core/skeleton/skeleton.h"

namespace sbmpd::cli {
namespace {

struct Options {
  explicit Options(CLI::App* sub) : config(sub) {}
  ConfigArgs config;
  std::string a, b, clips, output, normalized, heatmap;
  bool json = false, float32 = false;
};

int Run(const Options& o) {
  const StudyConfig config = o.config.Resolve();
  const SkeletonSequence a = ReadSkeletonCsv(o.a);
  SkeletonSequence b;
  if (!o.b.empty()) b = ReadSkeletonCsv(o.b);
  if (!o.clips.empty() && !o.b.empty()) throw Error(o.clips, "--clips describes A's concatenated clips: give A only");
  const std::vector<int64_t> layout =
      o.clips.empty() ? std::vector<int64_t>{} : ClipFrames(ReadClipLayout(o.clips, a.size(), o.a));
  const Comparison c = CompareSkeletons(a.poses, o.b.empty() ? nullptr : &b.poses, layout, config);
  // Every output or none (staged, then renamed together); none may overwrite an input.
  OutputSet out({o.a, o.b, o.clips});
  WriteNpyMatrix(out.Stage(o.output), c.filtered, o.float32);
  if (!o.normalized.empty()) WriteNpyMatrix(out.Stage(o.normalized), c.Normalized(), o.float32);
  if (!o.heatmap.empty()) WriteHeatmapPng(out.Stage(o.heatmap), c.Normalized(), config.matching.threshold);
  out.Commit();
  nlohmann::json j = {{"a", o.a}, {"b", o.b.empty() ? nlohmann::json() : nlohmann::json(o.b)},
                      {"rows", c.filtered.rows()}, {"cols", c.filtered.cols()},
                      {"clips", o.clips.empty() ? nlohmann::json() : nlohmann::json(o.clips)},
                      {"window_m", config.similarity.window_m}, {"align", config.similarity.align},
                      {"max_filtered_distance_m", c.max_filtered_m}, {"undefined_entries", c.undefined},
                      {"output", o.output}, {"config", StudyConfigJson(config)},
                      {"joint_weights", JointWeightsRecord(ToDistanceOptions(config.similarity).weights)}};
  if (o.json) PrintJson(j);
  else std::printf("similarity: %lld x %lld frames, window m = %d, max filtered distance %.4f m, %lld undefined\n",
                   static_cast<long long>(c.filtered.rows()), static_cast<long long>(c.filtered.cols()),
                   config.similarity.window_m, c.max_filtered_m, static_cast<long long>(c.undefined));
  return 0;
}

const CommandRegistrar reg("similarity", "Aligned frame distance matrix of skeleton sequences, temporally filtered (.npy)",
  [](CLI::App* sub) -> Runner {
    auto o = std::make_shared<Options>(sub);
    sub->add_option("A", o->a, "Skeleton CSV (rows of the matrix)")->required();
    sub->add_option("B", o->b, "Second skeleton CSV (columns); A against itself when omitted");
    sub->add_option("--clips", o->clips,
                    "A is several clips concatenated: a clip set JSON giving their names and frame counts in order "
                    "(the temporal filter runs within each clip block)");
    sub->add_option("-o,--output", o->output, "Filtered, unnormalised distance matrix S' (metres, .npy)")->required();
    sub->add_option("--normalized", o->normalized, "Also write S' / max(S') (.npy)");
    sub->add_option("--heatmap", o->heatmap, "Also write a heatmap PNG (normalised + thresholded)");
    o->config.Bind("-m,--window", "similarity.window_m");
    o->config.Bind("--threshold", "matching.threshold", "Threshold of the heatmap's second panel");
    o->config.BindFlag("--no-align", "similarity.align", false, "Compare raw world coordinates (ablation)");
    o->config.Bind("--joint-weights", "similarity.joint_weights");
    sub->add_flag("--float32", o->float32, "Write float32 instead of float64");
    sub->add_flag("--json", o->json, "Print a JSON summary");
    return [o] { return Run(*o); };
  });

}  // namespace
}  // namespace sbmpd::cli
