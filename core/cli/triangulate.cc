// sbmpd triangulate: OpenPose keypoint folder + calibration -> 3D skeleton CSV (method.md 3).
#include <algorithm>
#include <cstdio>
#include <memory>

#include <nlohmann/json.hpp>

#include "core/camera/calibration.h"
#include "core/cli/command.h"
#include "core/io/error.h"
#include "core/io/progress.h"
#include "core/keypoints/keypoint_folder.h"
#include "core/skeleton/skeleton.h"
#include "core/triangulation/sequence.h"

namespace sbmpd::cli {
namespace {

struct Options {
  std::string calib, keypoints, output;
  TriangulationOptions tri;
  bool json = false, quiet = false;
};

nlohmann::json SummaryJson(const Options& o, const TriangulationSummary& s) {
  nlohmann::json j;
  j["calibration"] = o.calib;
  j["keypoints"] = o.keypoints;
  j["output"] = o.output;
  j["parameters"] = {{"min_confidence", o.tri.min_confidence},
                     {"min_views", o.tri.min_views},
                     {"max_reprojection_px", o.tri.max_reprojection_px},
                     {"weight_by_confidence", o.tri.weight_by_confidence}};
  j["frames"] = s.frames;
  j["joints_total"] = s.joints_total;
  j["joints_triangulated"] = s.joints_triangulated;
  j["share_triangulated"] = s.joints_total ? double(s.joints_triangulated) / s.joints_total : 0.0;
  j["joints_too_few_views"] = s.joints_too_few_views;
  j["joints_degenerate"] = s.joints_degenerate;
  j["median_reprojection_px"] = std::isfinite(s.median_reprojection_px) ? nlohmann::json(s.median_reprojection_px) : nlohmann::json();
  j["cameras_without_folder"] = s.cameras_without_folder;
  nlohmann::json cams = nlohmann::json::array();
  for (const auto& c : s.cameras) {
    cams.push_back({{"name", c.name}, {"offered", c.offered}, {"used", c.used}, {"rejected", c.rejected},
                    {"rejected_share", c.offered ? double(c.rejected) / c.offered : 0.0},
                    {"median_reprojection_px", std::isfinite(c.median_reprojection_px) ? nlohmann::json(c.median_reprojection_px) : nlohmann::json()}});
  }
  j["cameras"] = cams;
  return j;
}

void PrintHuman(const TriangulationSummary& s) {
  std::printf("triangulated %lld frames: %.1f%% of joints (%lld too few views, %lld degenerate)\n", s.frames,
              s.joints_total ? 100.0 * s.joints_triangulated / s.joints_total : 0.0, s.joints_too_few_views,
              s.joints_degenerate);
  std::printf("median reprojection error: %.3f px\n", s.median_reprojection_px);
  std::printf("%-16s %10s %10s %10s %12s\n", "camera", "offered", "used", "rejected", "median px");
  for (const auto& c : s.cameras) {
    std::printf("%-16s %10lld %10lld %10lld %12.3f\n", c.name.c_str(), c.offered, c.used, c.rejected, c.median_reprojection_px);
  }
  std::vector<const CameraDiagnostics*> order;
  for (const auto& c : s.cameras) if (c.rejected > 0) order.push_back(&c);
  std::stable_sort(order.begin(), order.end(), [](const auto* a, const auto* b) {
    return double(a->rejected) / a->offered > double(b->rejected) / b->offered;
  });
  if (order.empty()) {
    std::printf("no views rejected\n");
  } else {
    std::printf("cameras most often rejected:");
    for (size_t i = 0; i < order.size() && i < 5; ++i) {
      std::printf(" %s (%.1f%%)", order[i]->name.c_str(), 100.0 * order[i]->rejected / order[i]->offered);
    }
    std::printf("\n");
  }
}

int Run(const Options& o) {
  const std::vector<Camera> cameras = ReadCalibrationToml(o.calib);
  const KeypointFolder folder = ScanKeypointFolder(o.keypoints, cameras);
  for (const auto& name : folder.cameras_without_folder) {
    std::fprintf(stderr, "sbmpd triangulate: warning: calibrated camera '%s' has no folder in %s: skipped\n",
                 name.c_str(), o.keypoints.c_str());
  }
  Progress progress("triangulate", static_cast<int64_t>(folder.frame_numbers.size()), "frames", !o.quiet && !o.json);
  const SequenceTriangulation result = TriangulateKeypointFolder(cameras, folder, o.tri, &progress);
  WriteSkeletonCsv(o.output, result.skeleton);
  if (o.json) PrintJson(SummaryJson(o, result.summary).dump(2));
  else if (!o.quiet) PrintHuman(result.summary);
  return 0;
}

const CommandRegistrar reg("triangulate", "Triangulate OpenPose 2D keypoints of calibrated cameras into 3D BODY_25 skeletons (CSV)",
  [](CLI::App* sub) -> Runner {
    auto o = std::make_shared<Options>();
    sub->add_option("--calib", o->calib, "Calibration TOML (Pose2Sim/anipose format)")->required();
    sub->add_option("--keypoints", o->keypoints, "Folder with one subfolder of OpenPose JSON per camera")->required();
    sub->add_option("-o,--output", o->output, "Output skeleton CSV")->required();
    sub->add_option("--min-confidence", o->tri.min_confidence, "Drop 2D joints below this confidence")->capture_default_str()->check(CLI::Range(0.0, 1.0));
    sub->add_option("--min-views", o->tri.min_views, "Fewest views for a joint")->capture_default_str()->check(CLI::Range(2, 1000));
    sub->add_option("--max-reprojection-px", o->tri.max_reprojection_px,
                    "Robust rejection bound in pixels (greedy worst-view removal); 0 = plain least squares")
        ->capture_default_str()->check(CLI::NonNegativeNumber);
    sub->add_flag("--weight-by-confidence", o->tri.weight_by_confidence, "Weight each ray by its confidence");
    sub->add_flag("--json", o->json, "Print a JSON summary instead of the table");
    sub->add_flag("-q,--quiet", o->quiet, "No progress or summary");
    return [o] { return Run(*o); };
  });

}  // namespace
}  // namespace sbmpd::cli
