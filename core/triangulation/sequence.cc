#include "core/triangulation/sequence.h"

#include <algorithm>
#include <functional>

#include "core/io/parallel.h"

namespace sbmpd {
namespace {

double Median(std::vector<float>& v) {
  if (v.empty()) return std::nan("");
  const size_t mid = v.size() / 2;
  std::nth_element(v.begin(), v.begin() + static_cast<std::ptrdiff_t>(mid), v.end());
  double m = v[mid];
  if (v.size() % 2 == 0) {
    m = 0.5 * (m + *std::max_element(v.begin(), v.begin() + static_cast<std::ptrdiff_t>(mid)));
  }
  return m;
}

}  // namespace

SequenceTriangulation TriangulateSequence(const std::vector<Camera>& cameras,
                                          const std::vector<long long>& frame_numbers,
                                          const DetectionLoader& load, const TriangulationOptions& options,
                                          Progress* progress) {
  const size_t n = frame_numbers.size();
  std::vector<FrameTriangulation> frames(n);
  ParallelFor(0, static_cast<int64_t>(n), [&](int64_t f) {
    frames[static_cast<size_t>(f)] = TriangulateFrame(cameras, load(static_cast<size_t>(f)), options);
    if (progress) progress->Add(1);
  }, 8);
  if (progress) progress->Finish();

  SequenceTriangulation out;
  out.skeleton.frame_numbers = frame_numbers;
  out.skeleton.poses.resize(n);
  const auto& names = Body25JointNames();
  std::vector<ExtraColumn> views(kNumJoints), errs(kNumJoints);
  for (int j = 0; j < kNumJoints; ++j) {
    views[j].name = names[j] + "_views";
    errs[j].name = names[j] + "_err_px";
    views[j].values.resize(n);
    errs[j].values.resize(n);
  }
  TriangulationSummary& s = out.summary;
  s.frames = static_cast<long long>(n);
  s.joints_total = static_cast<long long>(n) * kNumJoints;
  s.cameras.resize(cameras.size());
  for (size_t c = 0; c < cameras.size(); ++c) s.cameras[c].name = cameras[c].name;
  std::vector<std::vector<float>> residuals(cameras.size());
  std::vector<float> all_residuals;
  for (size_t f = 0; f < n; ++f) {
    out.skeleton.poses[f] = frames[f].pose;
    for (int j = 0; j < kNumJoints; ++j) {
      const JointTriangulation& jt = frames[f].joints[j];
      views[j].values[f] = jt.views_used;
      errs[j].values[f] = jt.rms_reprojection_px;
      switch (jt.status) {
        case JointStatus::kOk: ++s.joints_triangulated; break;
        case JointStatus::kTooFewViews: ++s.joints_too_few_views; break;
        case JointStatus::kDegenerate: ++s.joints_degenerate; break;
      }
      for (int c : jt.rejected_cameras) {
        ++s.cameras[static_cast<size_t>(c)].rejected;
        ++s.cameras[static_cast<size_t>(c)].offered;
      }
      for (const auto& [c, e] : jt.residuals_px) {
        ++s.cameras[static_cast<size_t>(c)].used;
        ++s.cameras[static_cast<size_t>(c)].offered;
        residuals[static_cast<size_t>(c)].push_back(static_cast<float>(e));
        all_residuals.push_back(static_cast<float>(e));
      }
    }
  }
  for (size_t c = 0; c < cameras.size(); ++c) s.cameras[c].median_reprojection_px = Median(residuals[c]);
  s.median_reprojection_px = Median(all_residuals);
  for (int j = 0; j < kNumJoints; ++j) out.skeleton.extras.push_back(std::move(views[j]));
  for (int j = 0; j < kNumJoints; ++j) out.skeleton.extras.push_back(std::move(errs[j]));
  return out;
}

SequenceTriangulation TriangulateKeypointFolder(const std::vector<Camera>& cameras, const KeypointFolder& folder,
                                                const TriangulationOptions& options, Progress* progress) {
  auto load = [&](size_t pos) { return LoadFrameDetections(folder, cameras.size(), pos); };
  SequenceTriangulation out = TriangulateSequence(cameras, folder.frame_numbers, load, options, progress);
  out.summary.cameras_without_folder = folder.cameras_without_folder;
  return out;
}

}  // namespace sbmpd
