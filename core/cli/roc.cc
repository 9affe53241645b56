// sbmpd roc: detector score + temporal ground truth -> ROC points and exact AUC (method.md 6, 6b). Numbers
// only (roc.csv, auc.json): the plots are drawn on the Python side (harness/plot_roc).
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <memory>
#include <sstream>

#include <nlohmann/json.hpp>

#include "core/cli/command.h"
#include "core/cli/validators.h"
#include "core/io/json_file.h"
#include "core/cli/config_args.h"
#include "core/evaluation/protocols.h"
#include "core/io/atomic_file.h"
#include "core/io/error.h"
#include "core/io/text.h"
#include "core/io/npy.h"
#include "core/io/output_set.h"
#include "core/pipeline/compare.h"
#include "core/pipeline/evaluate.h"

namespace sbmpd::cli {
namespace {

namespace fs = std::filesystem;

struct Options {
  explicit Options(CLI::App* sub) : config(sub) {}
  ConfigArgs config;
  std::string score, truth, blocks, out;
  bool truth_is_metres = false, json = false;
  int64_t exclude_band = -1;  // -1: 2m of the config's similarity window
  int max_points = 0;
};

nlohmann::json NumberOrNull(double v) { return std::isfinite(v) ? nlohmann::json(v) : nlohmann::json(); }

nlohmann::json Counts(const ProtocolRoc& p) {
  return {{"auc", NumberOrNull(p.roc.auc)}, {"positives", p.roc.positives}, {"negatives", p.roc.negatives},
          {"undefined_pairs", p.samples.undefined}, {"excluded_pairs", p.samples.excluded}};
}

int Run(const Options& o) {
  const StudyConfig config = o.config.Resolve();
  const double threshold = config.evaluation.tgt_threshold, strict_m = config.evaluation.strict_m;
  const MatrixRM score = ReadNpyMatrix(o.score);
  const MatrixRM truth = ReadNpyMatrix(o.truth);
  if (score.rows() != truth.rows() || score.cols() != truth.cols()) {
    throw Error(o.truth, "shape " + std::to_string(truth.rows()) + " x " + std::to_string(truth.cols()) +
                             " differs from the score's " + std::to_string(score.rows()) + " x " +
                             std::to_string(score.cols()) + " (" + o.score + ")");
  }
  if (score.rows() != score.cols()) {
    throw Error(o.score, "must be square (frames x frames), got " + std::to_string(score.rows()) + " x " +
                             std::to_string(score.cols()));
  }
  const std::vector<ClipBlock> blocks = o.blocks.empty() ? SingleBlock(score.rows()) : ReadClipBlocks(o.blocks);
  if (blocks.back().end != score.rows()) {
    throw Error(o.blocks, "clips cover " + std::to_string(blocks.back().end) + " frames but " + o.score + " has " +
                              std::to_string(score.rows()));
  }
  Evaluation evaluation;
  try {
    evaluation = Evaluate(score, truth, blocks, config, o.truth_is_metres, o.exclude_band);
  } catch (const Error& e) {
    throw Error(o.truth, e.what());
  }
  const ProtocolReport& r = evaluation.report;
  const int64_t exclude_band = evaluation.options.exclude_band;

  // Everything computed: now the outputs, each under a temporary name until all are written.
  EnsureOutputFolder(o.out);
  const fs::path csv = fs::path(o.out) / "roc.csv", js = fs::path(o.out) / "auc.json";
  std::vector<std::pair<std::string, const ProtocolRoc*>> curves = {
      {"all_pairs", &r.all_pairs}, {"self_similarity", &r.self_similarity},
      {"self_similarity_off_band", &r.self_similarity_off_band}};
  if (blocks.size() > 1) {
    for (const auto& name : r.clip_order) {
      curves.push_back({"clip:" + name, &r.per_clip.at(name)});
      curves.push_back({"clip_off_band:" + name, &r.per_clip_off_band.at(name)});
    }
  }
  std::ostringstream table;
  table << "curve,threshold,fpr,tpr\n";
  table.precision(10);
  for (const auto& [name, p] : curves) {
    if (!std::isfinite(p->roc.auc)) continue;
    for (const RocPoint& pt : ThinRocPoints(p->roc.points, o.max_points)) {
      table << name << ',' << (std::isfinite(pt.threshold) ? pt.threshold : -1.0) << ',' << pt.fpr << ',' << pt.tpr << '\n';
    }
  }
  nlohmann::json per_clip = nlohmann::json::object(), curve_auc = nlohmann::json::object();
  for (const auto& name : r.clip_order) {
    per_clip[name] = {{"frames", 0}, {"auc", NumberOrNull(r.per_clip.at(name).roc.auc)},
                      {"auc_off_band", NumberOrNull(r.per_clip_off_band.at(name).roc.auc)},
                      {"counts", Counts(r.per_clip.at(name))}, {"counts_off_band", Counts(r.per_clip_off_band.at(name))}};
  }
  for (const ClipBlock& b : blocks) per_clip[b.name]["frames"] = b.frames();
  for (const auto& [name, p] : curves) curve_auc[name] = NumberOrNull(p->roc.auc);
  nlohmann::json j = {
      {"auc", {{"all_pairs", NumberOrNull(r.all_pairs.roc.auc)},
               {"self_similarity", NumberOrNull(r.self_similarity.roc.auc)},
               {"self_similarity_off_band", NumberOrNull(r.self_similarity_off_band.roc.auc)},
               {"per_clip", per_clip}}},
      {"counts", {{"all_pairs", Counts(r.all_pairs)}, {"self_similarity", Counts(r.self_similarity)},
                  {"self_similarity_off_band", Counts(r.self_similarity_off_band)}}},
      {"curves", curve_auc},
      {"protocol",
       {{"positive", o.truth_is_metres ? "truth (metres, not normalised) < strict_m"
                                       : "truth / max(truth over the matrix under study) < threshold"},
        {"threshold", o.truth_is_metres ? nlohmann::json() : nlohmann::json(threshold)},
        {"strict_m", o.truth_is_metres ? nlohmann::json(strict_m) : nlohmann::json()},
        {"truth_is_metres", o.truth_is_metres},
        {"exclude_band", exclude_band},
        {"score", o.truth_is_metres ? "lower = more similar; normalised by its maximum over the whole matrix (one scale for every clip)"
                                    : "lower = more similar; normalised by its maximum over the matrix under study"},
        {"matrix_under_study", "all_pairs: the whole matrix; self_similarity and per clip: each clip's block"},
        {"pairs", "unordered pairs i < j; NaN in score or truth: left out and counted"}}},
      {"config", StudyConfigJson(config)},
      {"inputs", {{"score", o.score}, {"truth", o.truth}, {"blocks", o.blocks.empty() ? nlohmann::json() : nlohmann::json(o.blocks)},
                  {"frames", score.rows()}, {"clips", blocks.size()}}},
      {"outputs", {{"csv", csv.string()}, {"json", js.string()}}}};

  OutputSet out({o.score, o.truth});
  if (!o.blocks.empty()) out.AddInput(o.blocks);
  out.Write(csv, table.str());
  out.Write(js, DumpJson(j) + "\n");
  out.Commit();

  if (o.json) {
    PrintJson(j);
  } else {
    std::printf("roc: %lld frames, %zu clip(s), positive when %s\n", static_cast<long long>(score.rows()), blocks.size(),
                o.truth_is_metres ? ("TGT < " + CompactNumber(strict_m) + " m").c_str()
                                  : ("normalised TGT < " + CompactNumber(threshold)).c_str());
    for (const auto& [name, p] : curves) {
      if (name.rfind("clip", 0) == 0) continue;
      std::printf("  %-26s AUC %.6f  (%lld similar, %lld dissimilar, %lld undefined, %lld excluded)\n", name.c_str(),
                  p->roc.auc, static_cast<long long>(p->roc.positives), static_cast<long long>(p->roc.negatives),
                  static_cast<long long>(p->samples.undefined), static_cast<long long>(p->samples.excluded));
    }
  }
  return 0;
}

const CommandRegistrar reg("roc", "ROC curve and exact AUC of a score matrix against the temporal ground truth",
  [](CLI::App* sub) -> Runner {
    auto o = std::make_shared<Options>(sub);
    sub->add_option("--score", o->score, "Detector score S' (.npy, frames x frames; lower = more similar)")->required();
    sub->add_option("--truth", o->truth, "Temporal ground truth (.npy, same shape): normalised, or metres with --truth-is-metres")->required();
    o->config.Bind("--threshold", "evaluation.tgt_threshold");
    sub->add_flag("--truth-is-metres", o->truth_is_metres, "Strict protocol: similar when the truth in metres is below --strict-m");
    o->config.Bind("--strict-m", "evaluation.strict_m");
    sub->add_option("--exclude-band", o->exclude_band,
                    "Off-band protocols leave out |i-j| <= K (default 2m, m = [similarity] window_m)")
        ->check(IntegerRange(0, 1000000000));
    o->config.Bind("-m,--window", "similarity.window_m", "The detector's temporal window m (sets the default band 2m)");
    sub->add_option("--blocks", o->blocks, "A clip set JSON (as `sbmpd tgt --clips` writes): the clips laid end to end (self-similarity, per clip)");
    sub->add_option("-o,--out", o->out, "Output folder: roc.csv and auc.json (plot them with harness/plot_roc)")->required();
    sub->add_option("--max-points", o->max_points, "Thin each curve in roc.csv to ~N points (0 = every threshold)")
        ->capture_default_str()->check(IntegerRange(0, 100000000));
    sub->add_flag("--json", o->json, "Print auc.json to stdout");
    return [o] { return Run(*o); };
  });

}  // namespace
}  // namespace sbmpd::cli
