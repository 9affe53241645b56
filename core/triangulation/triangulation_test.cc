#include "core/triangulation/triangulation.h"

#include <gtest/gtest.h>

#include <random>

#include "core/synthetic/synthetic.h"

namespace sbmpd {
namespace {

constexpr double kPi = 3.14159265358979323846;

// A random rig of n distorted cameras on a sphere of radius 3-4 m around the origin, looking at it.
std::vector<Camera> RandomRig(int n, std::mt19937& rng) {
  std::uniform_real_distribution<double> u(0, 1);
  std::vector<Camera> cams;
  for (int i = 0; i < n; ++i) {
    const double az = 2 * kPi * u(rng), el = -0.3 + 1.2 * u(rng), r = 3 + u(rng);
    const Eigen::Vector3d eye(r * std::cos(el) * std::cos(az), r * std::cos(el) * std::sin(az), 1 + r * std::sin(el));
    const Eigen::Vector3d z = (Eigen::Vector3d(0, 0, 1) - eye).normalized();
    const Eigen::Vector3d x = z.cross(Eigen::Vector3d(0, 0, 1)).normalized(), y = z.cross(x);
    Camera c;
    c.name = "c" + std::to_string(i);
    c.width = c.height = 2048;
    const double f = 1200 + 800 * u(rng);
    c.K << f, 0, 1023.5 + 20 * (u(rng) - 0.5), 0, f * (1 + 0.01 * u(rng)), 1023.5, 0, 0, 1;
    c.dist = {-0.1 * u(rng), 0.03 * u(rng), 0.001 * (u(rng) - 0.5), 0.001 * (u(rng) - 0.5), 0.001 * u(rng)};
    c.cam_from_world_R.row(0) = x;
    c.cam_from_world_R.row(1) = y;
    c.cam_from_world_R.row(2) = z;
    c.cam_from_world_t = -c.cam_from_world_R * eye;
    cams.push_back(c);
  }
  return cams;
}

std::vector<RayObservation> Observe(const std::vector<Camera>& cams, const Eigen::Vector3d& X, double sigma,
                                    std::mt19937& rng, double confidence = 0.9) {
  std::normal_distribution<double> g(0, 1);
  std::vector<RayObservation> rays;
  for (size_t c = 0; c < cams.size(); ++c) {
    Eigen::Vector2d px;
    if (!ProjectToPixel(cams[c], X, &px)) continue;
    px += sigma * Eigen::Vector2d(g(rng), g(rng));
    rays.push_back(MakeRay(cams, static_cast<int>(c), {px, confidence}));
  }
  return rays;
}

TEST(Triangulation, RecoversExactPointsWithDistortedRigsOf2To53Cameras) {
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> u(-0.7, 0.7);
  for (int n : {2, 3, 5, 8, 12, 24, 53}) {
    const auto cams = RandomRig(n, rng);
    for (int trial = 0; trial < 20; ++trial) {
      const Eigen::Vector3d X(u(rng), u(rng), 1 + u(rng));
      const auto result = TriangulateJoint(cams, Observe(cams, X, 0.0, rng), TriangulationOptions{});
      ASSERT_EQ(result.status, JointStatus::kOk) << n;
      EXPECT_LT((result.point_in_world - X).norm(), 1e-9) << n << " cameras";
      EXPECT_EQ(result.views_used, n);
      EXPECT_LT(result.rms_reprojection_px, 1e-6);
    }
  }
}

TEST(Triangulation, ErrorFallsAsCamerasAreAdded) {
  std::mt19937 rng(11);
  std::uniform_real_distribution<double> u(-0.5, 0.5);
  double previous = 1e9;
  for (int n : {2, 4, 8, 16, 53}) {
    double sum = 0;
    const int trials = 300;
    for (int t = 0; t < trials; ++t) {
      const auto cams = RandomRig(n, rng);
      const Eigen::Vector3d X(u(rng), u(rng), 1 + u(rng));
      TriangulationOptions plain;
      plain.max_reprojection_px = 0;
      const auto r = TriangulateJoint(cams, Observe(cams, X, 2.0, rng), plain);
      ASSERT_EQ(r.status, JointStatus::kOk);
      sum += (r.point_in_world - X).norm();
    }
    const double mean = sum / trials;
    EXPECT_LT(mean, previous) << n << " cameras";
    previous = mean;
  }
  EXPECT_LT(previous, 0.002);  // 53 cameras, 2 px noise: well under 2 mm
}

TEST(Triangulation, ConfidentOutliersAreRejectedByDefault) {
  std::mt19937 rng(5);
  const auto cams = RandomRig(12, rng);
  const Eigen::Vector3d X(0.1, 0.2, 1.3);
  auto rays = Observe(cams, X, 0.5, rng);
  // Two confident views are off by 150 px (e.g. a left/right swap).
  for (int k : {2, 7}) rays[static_cast<size_t>(k)] = MakeRay(cams, rays[static_cast<size_t>(k)].camera,
                                                               {rays[static_cast<size_t>(k)].pixel + Eigen::Vector2d(150, -40), 0.95});
  const auto robust = TriangulateJoint(cams, rays, TriangulationOptions{});
  ASSERT_EQ(robust.status, JointStatus::kOk);
  EXPECT_LT((robust.point_in_world - X).norm(), 0.003);
  EXPECT_EQ(robust.views_used, 10);
  EXPECT_EQ(robust.rejected_cameras.size(), 2u);
  TriangulationOptions plain;
  plain.max_reprojection_px = 0;
  const auto ls = TriangulateJoint(cams, rays, plain);
  EXPECT_GT((ls.point_in_world - X).norm(), 0.01);  // the outliers pull plain least squares
}

TEST(Triangulation, ConsensusSurvivesViewsThatAgreeOnTheWrongPoint) {
  // 5 views: 3 see the joint, 2 see its mirror image 35 cm away (a detector that put both knees
  // on one leg). The greedy step from the least squares of all 5 starts between the two and can
  // drop good views first; the consensus finds the 3 that agree, which the other 2 cannot outvote.
  std::mt19937 rng(21);
  std::uniform_real_distribution<double> u(-1, 1);
  int greedy_wrong = 0;
  for (int trial = 0; trial < 20; ++trial) {
    const auto cams = RandomRig(5, rng);
    const Eigen::Vector3d X(0.1 * u(rng), 0.1 * u(rng), 0.6), mirror = X + Eigen::Vector3d(0.35, 0, 0);
    std::vector<RayObservation> rays;
    for (int c = 0; c < 5; ++c) {
      Eigen::Vector2d px;
      const Eigen::Vector3d& at = c < 3 ? X : mirror;
      ASSERT_TRUE(ProjectToPixel(cams[static_cast<size_t>(c)], at, &px));
      rays.push_back(MakeRay(cams, c, {px, 0.9}));
    }
    const auto robust = TriangulateJoint(cams, rays, TriangulationOptions{});
    ASSERT_EQ(robust.status, JointStatus::kOk);
    EXPECT_LT((robust.point_in_world - X).norm(), 1e-6) << trial;
    EXPECT_EQ(robust.views_used, 3) << trial;
    TriangulationOptions greedy;
    greedy.consensus = false;
    greedy_wrong += (TriangulateJoint(cams, rays, greedy).point_in_world - X).norm() > 0.05;
  }
  std::printf("greedy step alone: %d of 20 rigs more than 5 cm off\n", greedy_wrong);
  EXPECT_GE(greedy_wrong, 3);  // measured: 4 of these 20 rigs (seeded)
}

TEST(Triangulation, SingleViewAndParallelRaysAreDegenerate) {
  std::mt19937 rng(3);
  const auto cams = RandomRig(4, rng);
  const Eigen::Vector3d X(0, 0, 1);
  auto rays = Observe(cams, X, 0.0, rng);
  const auto one = TriangulateJoint(cams, {rays[0]}, TriangulationOptions{});
  EXPECT_EQ(one.status, JointStatus::kTooFewViews);
  EXPECT_FALSE(one.point_in_world.allFinite());
  // Two cameras on the same line of sight: parallel rays.
  Camera a = cams[0], b = cams[0];
  b.name = "b";
  const Eigen::Vector3d o = a.CenterInWorld();
  const Eigen::Vector3d o2 = o + 0.5 * (X - o).normalized();  // moved along its own ray
  b.cam_from_world_t = -b.cam_from_world_R * o2;
  const std::vector<Camera> pair = {a, b};
  const auto par = TriangulateJoint(pair, Observe(pair, X, 0.0, rng), TriangulationOptions{});
  EXPECT_EQ(par.status, JointStatus::kDegenerate);
  EXPECT_FALSE(par.point_in_world.allFinite());
}

TEST(Triangulation, LowConfidenceViewsAreDropped) {
  std::mt19937 rng(9);
  const auto cams = RandomRig(6, rng);
  const Eigen::Vector3d X(0.3, -0.1, 0.9);
  auto rays = Observe(cams, X, 0.0, rng);
  // Three views are wrong but unconfident: they must be dropped before solving.
  for (int k : {0, 1, 2}) {
    rays[static_cast<size_t>(k)] = MakeRay(cams, rays[static_cast<size_t>(k)].camera,
                                           {rays[static_cast<size_t>(k)].pixel + Eigen::Vector2d(300, 300), 0.2});
  }
  TriangulationOptions plain;
  plain.max_reprojection_px = 0;
  const auto r = TriangulateJoint(cams, rays, plain);
  ASSERT_EQ(r.status, JointStatus::kOk);
  EXPECT_EQ(r.views_used, 3);
  EXPECT_LT((r.point_in_world - X).norm(), 1e-9);
  TriangulationOptions strict = plain;
  strict.min_views = 4;
  EXPECT_EQ(TriangulateJoint(cams, rays, strict).status, JointStatus::kTooFewViews);
}

TEST(Triangulation, WholeFrameFromSyntheticRig) {
  const auto cams = MakeStudioRig(true);
  const auto poses = MakeWalkingSkeleton(3, 0);
  const auto det = ProjectPose(cams, poses[2], 0.0, 1, 2);
  const FrameTriangulation f = TriangulateFrame(cams, det, TriangulationOptions{});
  for (int j = 0; j < kNumJoints; ++j) {
    ASSERT_EQ(f.joints[j].status, JointStatus::kOk) << j;
    EXPECT_LT((f.pose[j] - poses[2][j]).norm(), 1e-9) << j;
  }
}

// Regression (issue 12): cameras all at one point gave every joint at the camera centre.
TEST(Triangulation, NoBaselineIsDegenerate) {
  std::mt19937 rng(7);
  std::vector<Camera> cams = RandomRig(4, rng);
  for (Camera& c : cams) c.cam_from_world_t = -c.cam_from_world_R * Eigen::Vector3d(0, 0, 5);  // one centre
  const std::vector<RayObservation> rays = Observe(cams, Eigen::Vector3d(0.1, 0.2, 1.0), 0.0, rng);
  ASSERT_GE(rays.size(), 2u);
  const JointTriangulation r = TriangulateJoint(cams, rays, TriangulationOptions{});
  EXPECT_EQ(r.status, JointStatus::kDegenerate);
  EXPECT_FALSE(r.point_in_world.allFinite());
}

// A point whose rays meet behind every camera is not a joint (rotations looking away).
TEST(Triangulation, BehindEveryCameraIsDegenerateAndNamed) {
  std::mt19937 rng(8);
  const std::vector<Camera> cams = RandomRig(3, rng);
  const Eigen::Vector3d X(0.1, -0.2, 1.1);
  const std::vector<RayObservation> rays = Observe(cams, X, 0.0, rng);
  ASSERT_EQ(rays.size(), 3u);
  // The same rays (the same lines), but every camera turned 180 degrees about its y axis, so that
  // X is behind each of them.
  std::vector<Camera> away = cams;
  for (Camera& c : away) {
    const Eigen::Vector3d centre = c.CenterInWorld();
    c.cam_from_world_R = Eigen::Vector3d(-1, 1, -1).asDiagonal() * c.cam_from_world_R;
    c.cam_from_world_t = -c.cam_from_world_R * centre;
  }
  TriangulationOptions plain;
  plain.max_reprojection_px = 0;
  for (const TriangulationOptions& o : {TriangulationOptions{}, plain}) {
    EXPECT_EQ(TriangulateJoint(cams, rays, o).status, JointStatus::kOk);
    const JointTriangulation t = TriangulateJoint(away, rays, o);
    EXPECT_EQ(t.status, JointStatus::kDegenerate);
    EXPECT_TRUE(t.behind_cameras);
  }
}
}  // namespace
}  // namespace sbmpd
