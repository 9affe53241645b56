// sbmpd similarity: skeleton CSV(s) -> filtered frame distance matrix (method.md 4-5).
#include <cstdio>
#include <memory>

#include <nlohmann/json.hpp>

#include "core/cli/command.h"
#include "core/io/npy.h"
#include "core/io/progress.h"
#include "core/similarity/distance_matrix.h"
#include "core/similarity/heatmap.h"
#include "core/similarity/temporal_filter.h"
#include "core/skeleton/skeleton.h"

namespace sbmpd::cli {
namespace {

struct Options {
  std::string a, b, output, normalized, heatmap;
  int window = 2;
  double threshold = 0.3;
  bool no_align = false, json = false, float32 = false;
};

int Run(const Options& o) {
  const SkeletonSequence a = ReadSkeletonCsv(o.a);
  SkeletonSequence b;
  if (!o.b.empty()) b = ReadSkeletonCsv(o.b);
  DistanceOptions dopt;
  dopt.align = !o.no_align;
  const MatrixRM S = o.b.empty() ? DistanceMatrix(a.poses, a.poses, dopt) : DistanceMatrix(a.poses, b.poses, dopt);
  const MatrixRM filtered = TemporalFilter(S, o.window);
  double max_value = 0;
  const MatrixRM normalized = NormalizeByMax(filtered, &max_value);
  long long undefined = 0;
  for (int64_t i = 0; i < filtered.size(); ++i) undefined += std::isnan(filtered.data()[i]) ? 1 : 0;
  // Write all outputs only after everything is computed (each atomically).
  WriteNpyMatrix(o.output, filtered, o.float32);
  if (!o.normalized.empty()) WriteNpyMatrix(o.normalized, normalized, o.float32);
  if (!o.heatmap.empty()) WriteHeatmapPng(o.heatmap, normalized, o.threshold);
  nlohmann::json j = {{"a", o.a}, {"b", o.b.empty() ? nlohmann::json() : nlohmann::json(o.b)},
                      {"rows", filtered.rows()}, {"cols", filtered.cols()}, {"window_m", o.window},
                      {"align", !o.no_align}, {"max_filtered_distance_m", max_value},
                      {"undefined_entries", undefined}, {"output", o.output}};
  if (o.json) PrintJson(j.dump(2));
  else std::printf("similarity: %lld x %lld frames, window m = %d, max filtered distance %.4f m, %lld undefined\n",
                   static_cast<long long>(filtered.rows()), static_cast<long long>(filtered.cols()), o.window,
                   max_value, undefined);
  return 0;
}

const CommandRegistrar reg("similarity", "Aligned frame distance matrix of skeleton sequences, temporally filtered (.npy)",
  [](CLI::App* sub) -> Runner {
    auto o = std::make_shared<Options>();
    sub->add_option("A", o->a, "Skeleton CSV (rows of the matrix)")->required();
    sub->add_option("B", o->b, "Second skeleton CSV (columns); A against itself when omitted");
    sub->add_option("-m,--window", o->window, "Temporal filter half-width m (2m binomial taps; 0 = none)")->capture_default_str()->check(CLI::Range(0, 1000));
    sub->add_option("-o,--output", o->output, "Filtered, unnormalised distance matrix S' (metres, .npy)")->required();
    sub->add_option("--normalized", o->normalized, "Also write S' / max(S') (.npy)");
    sub->add_option("--heatmap", o->heatmap, "Also write a heatmap PNG (normalised + thresholded)");
    sub->add_option("--threshold", o->threshold, "Threshold of the heatmap's second panel")->capture_default_str();
    sub->add_flag("--no-align", o->no_align, "Compare raw world coordinates (ablation)");
    sub->add_flag("--float32", o->float32, "Write float32 instead of float64");
    sub->add_flag("--json", o->json, "Print a JSON summary");
    return [o] { return Run(*o); };
  });

}  // namespace
}  // namespace sbmpd::cli
