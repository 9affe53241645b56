// sbmpd roc: detector score + temporal ground truth -> ROC points, exact AUC, plot (method.md 6, 6b).
#include <sys/wait.h>
#include <unistd.h>

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <memory>
#include <sstream>

#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "core/cli/command.h"
#include "core/cli/config_args.h"
#include "core/evaluation/protocols.h"
#include "core/groundtruth/tgt.h"
#include "core/io/atomic_file.h"
#include "core/io/error.h"
#include "core/io/npy.h"
#include "core/similarity/temporal_filter.h"

namespace sbmpd::cli {
namespace {

namespace fs = std::filesystem;

struct Options {
  explicit Options(CLI::App* sub) : config(sub) {}
  ConfigArgs config;
  std::string score, truth, blocks, out, title, plot_script, save_score;
  int filter_window = -1;
  bool truth_is_metres = false, json = false, no_plot = false;
  int64_t exclude_band = -1;  // -1: 2m of the config's similarity window
  int max_points = 0;
};

std::string Compact(double v) {
  char b[32];
  std::snprintf(b, sizeof(b), "%g", v);
  return b;
}

nlohmann::json NumberOrNull(double v) { return std::isfinite(v) ? nlohmann::json(v) : nlohmann::json(); }

nlohmann::json Counts(const ProtocolRoc& p) {
  return {{"auc", NumberOrNull(p.roc.auc)}, {"positives", p.roc.positives}, {"negatives", p.roc.negatives},
          {"undefined_pairs", p.samples.undefined}, {"excluded_pairs", p.samples.excluded}};
}

// The plotting script: --plot-script, else $SBMPD_PLOT_ROC, else harness/plot_roc beside the
// build folder that holds this executable (the source tree layout). Empty when none exists.
std::string FindPlotScript(const std::string& given) {
  if (!given.empty()) return given;
  if (const char* env = std::getenv("SBMPD_PLOT_ROC")) return env;
  std::error_code ec;
  const fs::path exe = fs::read_symlink("/proc/self/exe", ec);
  if (ec) return "";
  for (fs::path dir = exe.parent_path(); !dir.empty() && dir != dir.root_path(); dir = dir.parent_path()) {
    const fs::path candidate = dir / "harness" / "plot_roc";
    if (fs::exists(candidate)) return candidate.string();
  }
  return "";
}

// Fallback when no matplotlib script runs: the pooled curves drawn with OpenCV.
void PlotWithOpenCv(const fs::path& png, const std::vector<std::pair<std::string, const RocResult*>>& curves) {
  const int size = 640, margin = 60, w = size - 2 * margin;
  cv::Mat img(size, size, CV_8UC3, cv::Scalar(255, 255, 255));
  cv::rectangle(img, {margin, margin}, {margin + w, margin + w}, cv::Scalar(0, 0, 0), 1);
  cv::line(img, {margin, margin + w}, {margin + w, margin}, cv::Scalar(180, 180, 180), 1);
  const cv::Scalar colours[] = {{200, 80, 0}, {0, 120, 255}, {40, 160, 40}, {160, 0, 160}};
  for (size_t c = 0; c < curves.size(); ++c) {
    const auto pts = ThinRocPoints(curves[c].second->points, 2000);
    std::vector<cv::Point> poly;
    for (const RocPoint& p : pts) poly.emplace_back(margin + int(p.fpr * w), margin + w - int(p.tpr * w));
    cv::polylines(img, poly, false, colours[c % 4], 2, cv::LINE_AA);
    char label[160];
    std::snprintf(label, sizeof(label), "%s (AUC %.4f)", curves[c].first.c_str(), curves[c].second->auc);
    cv::putText(img, label, {margin + 150, margin + w - 20 - 22 * int(c)}, cv::FONT_HERSHEY_SIMPLEX, 0.5,
                colours[c % 4], 1, cv::LINE_AA);
  }
  cv::putText(img, "false positive rate", {size / 2 - 80, size - 20}, cv::FONT_HERSHEY_SIMPLEX, 0.5, {0, 0, 0}, 1);
  cv::putText(img, "true positive rate", {5, margin - 15}, cv::FONT_HERSHEY_SIMPLEX, 0.5, {0, 0, 0}, 1);
  if (!cv::imwrite(png.string(), img)) throw Error(png.string(), "cannot write PNG");
}

int RunScript(const std::vector<std::string>& args) {
  const pid_t pid = fork();
  if (pid < 0) return -1;
  if (pid == 0) {
    std::vector<char*> argv;
    for (const auto& a : args) argv.push_back(const_cast<char*>(a.c_str()));
    argv.push_back(nullptr);
    execvp(argv[0], argv.data());
    _exit(127);
  }
  int status = 0;
  if (waitpid(pid, &status, 0) < 0) return -1;
  return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
}

int Run(const Options& o) {
  const StudyConfig config = o.config.Resolve();
  const double threshold = config.evaluation.tgt_threshold, strict_m = config.evaluation.strict_m;
  const int64_t exclude_band = o.exclude_band >= 0 ? o.exclude_band : 2 * static_cast<int64_t>(config.similarity.window_m);
  MatrixRM score = ReadNpyMatrix(o.score);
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
  if (o.filter_window >= 0) {
    // An unfiltered S over clips concatenated (e.g. `similarity ALL.csv --window 0`): the
    // detector's temporal filter within each clip pair's block, as `similarity A B` would give.
    std::vector<int64_t> frames;
    for (const ClipBlock& b : blocks) frames.push_back(b.frames());
    score = TemporalFilterBlocks(score, frames, frames, o.filter_window);
  }
  ProtocolOptions po;
  po.threshold = threshold;
  po.truth_is_metres = o.truth_is_metres;
  po.strict_m = strict_m;
  po.exclude_band = exclude_band;
  ProtocolReport r;
  try {
    r = EvaluateProtocols(score, truth, blocks, po);
  } catch (const Error& e) {
    throw Error(o.truth, e.what());
  }

  // Everything computed: now the outputs, each under a temporary name until all are written.
  fs::create_directories(o.out);
  if (!o.save_score.empty()) WriteNpyMatrix(o.save_score, NormalizeByMax(score));
  const fs::path csv = fs::path(o.out) / "roc.csv", js = fs::path(o.out) / "auc.json", png = fs::path(o.out) / "roc.png";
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
      {"outputs", {{"csv", csv.string()}, {"json", js.string()}, {"png", o.no_plot ? nlohmann::json() : nlohmann::json(png.string())}}}};

  const fs::path csv_tmp = TemporarySibling(csv), js_tmp = TemporarySibling(js), png_tmp = fs::path(o.out) / (".roc.tmp-" + std::to_string(::getpid()) + ".png");
  auto cleanup = [&] {
    std::error_code ec;
    for (const auto& p : {csv_tmp, js_tmp, png_tmp}) fs::remove(p, ec);
  };
  try {
    WriteFileAtomic(csv_tmp, table.str());
    WriteFileAtomic(js_tmp, j.dump(2) + "\n");
    std::string plotter = "none";
    if (!o.no_plot) {
      const std::string script = FindPlotScript(o.plot_script);
      int rc = -1;
      if (!script.empty()) {
        std::vector<std::string> args{script, "--out", png_tmp.string(), "--auc", js_tmp.string(), "--title",
                                      o.title.empty() ? (o.truth_is_metres ? "ROC, strict protocol: similar when TGT < " + Compact(strict_m) + " m"
                                                                           : "ROC, poster protocol: similar when normalised TGT < " + Compact(threshold))
                                                      : o.title};
        for (const char* c : {"all_pairs", "self_similarity", "self_similarity_off_band"}) {
          args.insert(args.end(), {"--curve", csv_tmp.string(), c, c});
        }
        rc = RunScript(args);
      }
      if (rc == 0 && fs::exists(png_tmp)) {
        plotter = "matplotlib";
      } else {
        if (!script.empty()) std::fprintf(stderr, "sbmpd roc: warning: %s failed (exit %d); drawing with OpenCV\n", script.c_str(), rc);
        PlotWithOpenCv(png_tmp, {{"all pairs", &r.all_pairs.roc}, {"self-similarity", &r.self_similarity.roc},
                                 {"self-similarity off band", &r.self_similarity_off_band.roc}});
        plotter = "opencv";
      }
    }
    fs::rename(csv_tmp, csv);
    fs::rename(js_tmp, js);
    if (!o.no_plot) fs::rename(png_tmp, png);
    j["plotter"] = plotter;
  } catch (...) {
    cleanup();
    throw;
  }

  if (o.json) {
    PrintJson(j.dump(2));
  } else {
    std::printf("roc: %lld frames, %zu clip(s), positive when %s\n", static_cast<long long>(score.rows()), blocks.size(),
                o.truth_is_metres ? ("TGT < " + Compact(strict_m) + " m").c_str()
                                  : ("normalised TGT < " + Compact(threshold)).c_str());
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
        ->check(CLI::NonNegativeNumber);
    o->config.Bind("-m,--window", "similarity.window_m", "The detector's temporal window m (sets the default band 2m)");
    sub->add_option("--blocks", o->blocks, "clips.json: the clips' frame ranges (self-similarity, per clip)");
    sub->add_option("-o,--out", o->out, "Output folder: roc.csv, auc.json, roc.png")->required();
    sub->add_option("--filter-window", o->filter_window,
                    "The score is unfiltered: apply the temporal filter (this m) within each clip pair block of --blocks first")
        ->check(CLI::Range(0, 1000));
    sub->add_option("--save-score", o->save_score, "Write the (filtered) score normalised by its maximum (.npy)");
    sub->add_option("--max-points", o->max_points, "Thin each curve in roc.csv to ~N points (0 = every threshold)")->capture_default_str()->check(CLI::NonNegativeNumber);
    sub->add_option("--title", o->title, "Plot title");
    sub->add_option("--plot-script", o->plot_script, "Plotting script (default: $SBMPD_PLOT_ROC or harness/plot_roc)");
    sub->add_flag("--no-plot", o->no_plot, "Write no PNG");
    sub->add_flag("--json", o->json, "Print auc.json to stdout");
    return [o] { return Run(*o); };
  });

}  // namespace
}  // namespace sbmpd::cli
