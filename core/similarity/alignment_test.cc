#include "core/similarity/alignment.h"

#include <gtest/gtest.h>

#include <random>

#include "core/similarity/distance_matrix.h"
#include "core/synthetic/synthetic.h"

namespace sbmpd {
namespace {

constexpr double kPi = 3.14159265358979323846;

Pose Transform(const Pose& p, const Eigen::Matrix3d& R, const Eigen::Vector3d& t) {
  Pose out;
  for (int j = 0; j < kNumJoints; ++j) out[j] = JointPresent(p, j) ? Eigen::Vector3d(R * p[j] + t) : p[j];
  return out;
}

Eigen::Matrix3d Rz(double a) { return Eigen::AngleAxisd(a, Eigen::Vector3d::UnitZ()).toRotationMatrix(); }

TEST(Alignment, TurnAboutUpAxisAndFloorMoveGiveZeroDistance) {
  const auto poses = MakeWalkingSkeleton(40, 5);
  std::mt19937 rng(1);
  std::uniform_real_distribution<double> u(-2, 2);
  // Angles over (-pi, pi], including both ends and near-degenerate ones.
  std::vector<double> angles = {kPi, -kPi + 1e-9, 0.0, 1e-12, kPi / 2, -kPi / 2, 3.0, -3.0};
  for (int i = 0; i < 40; ++i) angles.push_back(-kPi + 2 * kPi * (i + 0.5) / 40);
  for (double a : angles) {
    for (int f : {0, 17, 33}) {
      const Pose moved = Transform(poses[f], Rz(a), Eigen::Vector3d(u(rng), u(rng), 0));
      EXPECT_NEAR(AlignedDistance(poses[f], moved), 0.0, 1e-9) << a;
      EXPECT_NEAR(AlignedDistance(moved, poses[f]), 0.0, 1e-9) << a;
      const YawAlignment t = AlignYaw(moved, poses[f]);
      ASSERT_TRUE(t.valid);
      // The recovered angle equals a (mod 2 pi).
      EXPECT_NEAR(std::remainder(t.theta - a, 2 * kPi), 0.0, 1e-9) << a;
    }
  }
}

TEST(Alignment, TurnAboutAnotherAxisOrVerticalMoveIsNotFree) {
  const auto poses = MakeWalkingSkeleton(10, 0);
  const Eigen::Matrix3d Rx = Eigen::AngleAxisd(0.3, Eigen::Vector3d::UnitX()).toRotationMatrix();
  const Pose tilted = Transform(poses[4], Rx, Eigen::Vector3d::Zero());
  EXPECT_GT(AlignedDistance(poses[4], tilted), 0.5);
  const Pose lifted = Transform(poses[4], Eigen::Matrix3d::Identity(), Eigen::Vector3d(0, 0, 0.1));
  EXPECT_NEAR(AlignedDistance(poses[4], lifted), 25 * 0.1, 1e-9);  // z is never aligned
}

TEST(Alignment, ClosedFormAngleAgreesWithBruteForce) {
  const auto poses = MakeWalkingSkeleton(60, 0);
  std::mt19937 rng(2);
  for (int trial = 0; trial < 20; ++trial) {
    const Pose& a = poses[rng() % 60];
    const Pose& b = poses[rng() % 60];
    const YawAlignment t = AlignYaw(a, b);
    // Brute force over theta of the sum of squared x-y distances (what the closed form minimises).
    auto cost = [&](double th) {
      YawAlignment s = t;
      s.theta = th;
      double c = 0;
      for (int j = 0; j < kNumJoints; ++j) c += (a[j] - s.Apply(b[j])).squaredNorm();
      return c;
    };
    double best = 0, best_cost = 1e300;
    for (int i = 0; i < 200000; ++i) {
      const double th = -kPi + 2 * kPi * i / 200000;
      const double c = cost(th);
      if (c < best_cost) { best_cost = c; best = th; }
    }
    EXPECT_NEAR(std::remainder(t.theta - best, 2 * kPi), 0.0, 1e-4);
    EXPECT_LE(cost(t.theta), best_cost + 1e-12);
  }
}

TEST(Alignment, MissingJointsAreExcludedAndTheSumRescaled) {
  const auto poses = MakeWalkingSkeleton(20, 0);
  Pose a = poses[3], b = poses[12];
  const double full = AlignedDistance(a, b);
  // Manually: distance over the joints present in both, scaled by 25 / |J|.
  for (int j : {0, 4, 7, 20}) a[j] = Eigen::Vector3d::Constant(std::nan(""));
  b[22] = Eigen::Vector3d::Constant(std::nan(""));
  const YawAlignment t = AlignYaw(a, b);
  EXPECT_EQ(t.common_joints, 20);
  double sum = 0;
  for (int j = 0; j < kNumJoints; ++j) if (JointPresent(a, j) && JointPresent(b, j)) sum += (a[j] - t.Apply(b[j])).norm();
  EXPECT_NEAR(AlignedDistance(a, b), sum * 25.0 / 20.0, 1e-12);
  EXPECT_NE(AlignedDistance(a, b), full);
  // Fewer than 10 common joints: undefined.
  for (int j = 0; j < 16; ++j) a[j] = Eigen::Vector3d::Constant(std::nan(""));
  EXPECT_TRUE(std::isnan(AlignedDistance(a, b)));
}

TEST(DistanceMatrix, FastKernelMatchesReferenceAndIsSymmetric) {
  auto poses = MakeWalkingSkeleton(50, 5, 0.7);
  poses[10][3] = Eigen::Vector3d::Constant(std::nan(""));  // exercises the slow path
  const MatrixRM fast = DistanceMatrix(poses, poses);
  const MatrixRM ref = DistanceMatrixReference(poses, poses);
  ASSERT_EQ(fast.rows(), 50);
  for (int i = 0; i < 50; ++i) {
    for (int j = 0; j < 50; ++j) {
      EXPECT_NEAR(fast(i, j), ref(i, j), 1e-5 * (1 + ref(i, j)));
      EXPECT_EQ(fast(i, j), fast(j, i));
    }
    EXPECT_NEAR(fast(i, i), 0.0, 1e-5);
  }
  const auto other = MakeWalkingSkeleton(30, 0, 2.0);
  const MatrixRM ab = DistanceMatrix(poses, other), abr = DistanceMatrixReference(poses, other);
  EXPECT_EQ(ab.cols(), 30);
  EXPECT_LT((ab - abr).cwiseAbs().maxCoeff(), 1e-4);
  DistanceOptions raw;
  raw.align = false;
  const MatrixRM noalign = DistanceMatrix(poses, other, raw);
  EXPECT_GT(noalign(0, 0), ab(0, 0));
}

}  // namespace
}  // namespace sbmpd
