// Per-camera diagnostics: a camera with a bad calibration stands out (suspect_cameras).
#include "core/triangulation/sequence.h"

#include <gtest/gtest.h>

#include "core/synthetic/synthetic.h"

namespace sbmpd {
namespace {

// Detections made with the true rig; triangulated with `rig` (possibly mis-calibrated).
SequenceTriangulation TriangulateWalk(const std::vector<Camera>& truth, const std::vector<Camera>& rig,
                          const TriangulationOptions& options) {
  const std::vector<Pose> poses = MakeWalkingSkeleton(30);
  std::vector<long long> frames;
  for (size_t f = 0; f < poses.size(); ++f) frames.push_back(static_cast<long long>(f));
  return TriangulateSequence(
      rig, frames, [&](size_t f) { return ProjectPose(truth, poses[f], 1.0, 3, static_cast<int64_t>(f)); }, options);
}

std::vector<Camera> RotatedCamera(std::vector<Camera> cams, size_t which, double degrees) {
  const double a = degrees * 3.14159265358979323846 / 180.0;
  // Turn the camera about its own y axis (a pan): cam_from_world_R <- R_y(a) * R.
  cams[which].cam_from_world_R = Eigen::AngleAxisd(a, Eigen::Vector3d::UnitY()).toRotationMatrix() * cams[which].cam_from_world_R;
  cams[which].cam_from_world_t = Eigen::AngleAxisd(a, Eigen::Vector3d::UnitY()).toRotationMatrix() * cams[which].cam_from_world_t;
  return cams;
}

TEST(TriangulationDiagnostics, CleanRigHasNoSuspects) {
  const auto cams = MakeStudioRig(false, 16);
  for (double bound : {20.0, 0.0}) {
    TriangulationOptions o;
    o.max_reprojection_px = bound;
    const auto r = TriangulateWalk(cams, cams, o);
    EXPECT_TRUE(r.summary.suspect_cameras.empty()) << "bound " << bound << ": " << r.summary.suspect_cameras.front();
    for (const auto& c : r.summary.cameras) {
      EXPECT_EQ(c.frames_detected, 30) << c.name;
      EXPECT_GT(c.contributed_share, 0.5) << c.name;  // each camera sees most joints
      EXPECT_LE(c.contributed_share, 1.0) << c.name;
    }
  }
}

TEST(TriangulationDiagnostics, MiscalibratedCameraIsFlagged) {
  const auto truth = MakeStudioRig(false, 16);
  const size_t bad = 5;
  const auto rig = RotatedCamera(truth, bad, 1.0);  // 1 degree: ~34 px at f = 1926 (the studio rig)
  for (double bound : {20.0, 0.0}) {
    TriangulationOptions o;
    o.max_reprojection_px = bound;
    const auto r = TriangulateWalk(truth, rig, o);
    ASSERT_EQ(r.summary.suspect_cameras.size(), 1u) << "bound " << bound;
    EXPECT_EQ(r.summary.suspect_cameras[0], truth[bad].name);
    EXPECT_TRUE(r.summary.cameras[bad].suspect);
    if (bound > 0) {
      EXPECT_GT(r.summary.cameras[bad].rejected_share, 0.5);
      EXPECT_LT(r.summary.cameras[bad].contributed_share, 0.5);
    } else {
      EXPECT_EQ(r.summary.cameras[bad].rejected, 0);
      double others = 0;
      for (size_t c = 0; c < truth.size(); ++c) if (c != bad) others = std::max(others, r.summary.cameras[c].median_reprojection_px);
      EXPECT_GT(r.summary.cameras[bad].median_reprojection_px, 3 * others);
    }
  }
}

TEST(TriangulationDiagnostics, FewObservationsAreNeverSuspect) {
  TriangulationSummary s;
  s.joints_triangulated = 10;
  s.cameras.resize(3);
  for (size_t c = 0; c < 3; ++c) {
    s.cameras[c].name = "c" + std::to_string(c);
    s.cameras[c].offered = 100;
    s.cameras[c].used = 90;
    s.cameras[c].rejected = 10;
    s.cameras[c].median_reprojection_px = 1.0;
  }
  s.cameras[2].offered = 10;  // below the 20-observation floor
  s.cameras[2].rejected = 10;
  s.cameras[2].median_reprojection_px = 50;
  FinishDiagnostics(&s);
  EXPECT_TRUE(s.suspect_cameras.empty());
  s.cameras[2].offered = 100;
  s.cameras[2].rejected = 60;
  FinishDiagnostics(&s);
  ASSERT_EQ(s.suspect_cameras.size(), 1u);
  EXPECT_EQ(s.suspect_cameras[0], "c2");
  EXPECT_DOUBLE_EQ(s.cameras[2].rejected_share, 0.6);
}

}  // namespace
}  // namespace sbmpd
