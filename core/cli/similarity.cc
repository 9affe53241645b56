// sbmpd similarity: skeleton CSV(s) -> filtered frame distance matrix (method.md 4-5), streamed
// (core/pipeline/streaming.h): the full matrix only on request, written tile by tile.
#include <cstdio>
#include <memory>

#include <nlohmann/json.hpp>

#include "core/cli/command.h"
#include "core/io/output_set.h"
#include "core/cli/config_args.h"
#include "core/cli/streaming_args.h"
#include "core/io/error.h"
#include "core/io/npy.h"
#include "core/pipeline/compare.h"
#include "core/pipeline/streaming.h"
#include "core/similarity/joint_weights.h"
#include "core/similarity/heatmap.h"
#include "core/skeleton/skeleton.h"

namespace sbmpd::cli {
namespace {

struct Options {
  explicit Options(CLI::App* sub) : config(sub) {}
  ConfigArgs config;
  StreamingArgs streaming;
  std::string a, b, clips, output, normalized, heatmap;
  bool json = false, float32 = false;
};

// Writes the streamed S' (and, given the maximum, S' / max) into .npy files tile by tile.
class NpySink : public FilteredTileSink {
 public:
  NpySink(NpyMatrixWriter* filtered, NpyMatrixWriter* normalized, double max) : s_(filtered), n_(normalized), max_(max) {}
  void Put(int64_t r0, int64_t c0, int64_t rows, int64_t cols, const double* v, int64_t stride) override {
    if (s_) s_->WriteBlock(r0, c0, rows, cols, v, stride);
    if (!n_) return;
    std::vector<double> scaled(static_cast<size_t>(rows * cols));
    for (int64_t i = 0; i < rows; ++i)
      for (int64_t j = 0; j < cols; ++j)
        scaled[static_cast<size_t>(i * cols + j)] = max_ > 0 ? v[i * stride + j] / max_ : v[i * stride + j];
    n_->WriteBlock(r0, c0, rows, cols, scaled.data(), cols);
  }

 private:
  NpyMatrixWriter *s_, *n_;
  double max_;
};

int Run(const Options& o) {
  const StudyConfig config = o.config.Resolve();
  StreamingOptions so = o.streaming.Options("similarity", !o.json);
  const SkeletonSequence a = ReadSkeleton(o.a);
  SkeletonSequence b;
  if (!o.b.empty()) b = ReadSkeleton(o.b);
  if (!o.clips.empty() && !o.b.empty()) throw Error(o.clips, "--clips describes A's concatenated clips: give A only");
  const std::vector<int64_t> layout =
      o.clips.empty() ? std::vector<int64_t>{} : ClipFrames(ReadClipLayout(o.clips, a.size(), o.a));
  const std::vector<Pose>* columns = o.b.empty() ? nullptr : &b.poses;
  // Every output or none (staged, then renamed together); none may overwrite an input.
  OutputSet out({o.a, o.b, o.clips});
  const std::filesystem::path s_path = o.output.empty() ? std::filesystem::path() : out.Stage(o.output);
  const std::filesystem::path n_path = o.normalized.empty() ? std::filesystem::path() : out.Stage(o.normalized);
  const std::filesystem::path h_path = o.heatmap.empty() ? std::filesystem::path() : out.Stage(o.heatmap);
  const CooperativeInterrupt interrupt;
  so.heatmap_side = o.heatmap.empty() ? 0 : kHeatmapCells;
  // The normalised matrix needs max(S') before its first tile: a first pass finds it.
  double max_known = 0;
  StreamingResult first_pass;
  if (!o.normalized.empty()) {
    StreamingOptions first = so;
    first.heatmap_side = 0;
    first.progress_label = "similarity (pass 1 of 2: the maximum)";
    first_pass = StreamCompare(a.poses, columns, layout, config, first);
    max_known = first_pass.max_filtered_m;
    so.resolved = &first_pass.resolved;  // the second pass uses the weights the first read
    so.progress_label = "similarity (pass 2 of 2)";
  }
  const int64_t rows = static_cast<int64_t>(a.size()), cols = columns ? static_cast<int64_t>(b.size()) : rows;
  const bool f32 = o.float32;
  std::unique_ptr<NpyMatrixWriter> s_writer, n_writer;
  if (!s_path.empty()) s_writer = std::make_unique<NpyMatrixWriter>(s_path, rows, cols, f32);
  if (!n_path.empty()) n_writer = std::make_unique<NpyMatrixWriter>(n_path, rows, cols, f32);
  NpySink sink(s_writer.get(), n_writer.get(), max_known);
  if (s_writer || n_writer) so.sink = &sink;
  const StreamingResult c = StreamCompare(a.poses, columns, layout, config, so);
  if (s_writer) s_writer->Close();
  if (n_writer) n_writer->Close();
  if (!h_path.empty()) {
    const MatrixRM pooled = c.max_filtered_m > 0 ? MatrixRM(c.pooled / c.max_filtered_m) : c.pooled;
    WriteHeatmapPng(h_path, pooled, config.matching.threshold);
  }
  out.Commit();
  nlohmann::json j = {{"a", o.a}, {"b", o.b.empty() ? nlohmann::json() : nlohmann::json(o.b)},
                      {"rows", c.rows}, {"cols", c.cols},
                      {"clips", o.clips.empty() ? nlohmann::json() : nlohmann::json(o.clips)},
                      {"window_m", config.similarity.window_m}, {"align", config.similarity.align},
                      {"max_filtered_distance_m", c.max_filtered_m}, {"undefined_entries", c.undefined},
                      {"output", o.output.empty() ? nlohmann::json() : nlohmann::json(o.output)},
                      {"dtype", f32 ? "float32" : "float64"},
                      {"heatmap_pool", o.heatmap.empty() ? nlohmann::json() : nlohmann::json(c.pool_factor)},
                      {"streaming", {{"memory_bytes", so.memory_bytes}, {"tile", c.stats.tile_side},
                                     {"tiles", c.stats.tiles}, {"recomputed_tiles", c.stats.recomputed_tiles}}},
                      {"config", StudyConfigJson(config)},
                      {"joint_weights", JointWeightsRecord(c.resolved.distance.weights)}};
  if (o.json) PrintJson(j);
  else std::printf("similarity: %lld x %lld frames, window m = %d, max filtered distance %.4f m, %lld undefined\n",
                   static_cast<long long>(c.rows), static_cast<long long>(c.cols),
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
    sub->add_option("-o,--output", o->output,
                    "Write the filtered, unnormalised distance matrix S' (metres, .npy written tile by tile: "
                    "rows x cols x 8 bytes on disk, 4 with --float32). Without it no full matrix is made");
    sub->add_option("--normalized", o->normalized, "Also write S' / max(S') (.npy)");
    sub->add_option("--heatmap", o->heatmap,
                    "Also write a heatmap PNG (normalised + thresholded; beyond 1024 frames each pixel is the "
                    "minimum of the cells it covers)");
    o->config.Bind("-m,--window", "similarity.window_m");
    o->config.Bind("--threshold", "matching.threshold", "Threshold of the heatmap's second panel");
    o->config.BindFlag("--no-align", "similarity.align", false, "Compare raw world coordinates (ablation)");
    o->config.Bind("--joint-weights", "similarity.joint_weights");
    sub->add_flag("--float32", o->float32, "Write float32 instead of float64 (half the disk; docs/formats.md)");
    o->streaming.Bind(sub);
    sub->add_flag("--json", o->json, "Print a JSON summary");
    return [o] { return Run(*o); };
  });

}  // namespace
}  // namespace sbmpd::cli
