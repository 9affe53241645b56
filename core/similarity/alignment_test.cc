#include "core/similarity/alignment.h"

#include <gtest/gtest.h>

#include <random>
#include <utility>
#include <vector>

#include "core/io/error.h"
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

// Seeded random weights in [0, 1], a few exactly zero, not normalised (the type normalises).
JointWeights RandomWeights(uint32_t seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(0, 1);
  std::array<double, kNumJoints> w{};
  for (int j = 0; j < kNumJoints; ++j) w[j] = j % 7 == 3 ? 0.0 : u(rng);
  return JointWeights("random", "test", "test", w);
}

// The same weights times k (the formulas are invariant to the scale).
JointWeights Scaled(const JointWeights& w, double k) {
  std::array<double, kNumJoints> s{};
  for (int j = 0; j < kNumJoints; ++j) s[j] = k * w.weight(j);
  return JointWeights("scaled", "test", "test", s);
}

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

// Weighted sum over the joints present in both: sum_j w_j ||a_j - T(b_j)||^2 with T mapping the
// weighted centroid of b to that of a, for a given angle (what the weighted closed form minimises).
double WeightedSquaredCost(const Pose& a, const Pose& b, const JointWeights& w, double theta,
                           const Eigen::Vector2d& offset = Eigen::Vector2d::Zero()) {
  Eigen::Vector2d ca(0, 0), cb(0, 0);
  double ws = 0;
  for (int j = 0; j < kNumJoints; ++j) {
    if (!JointPresent(a, j) || !JointPresent(b, j)) continue;
    ca += w.weight(j) * a[j].head<2>();
    cb += w.weight(j) * b[j].head<2>();
    ws += w.weight(j);
  }
  ca /= ws;
  cb /= ws;
  double c = 0;
  for (int j = 0; j < kNumJoints; ++j) {
    if (!JointPresent(a, j) || !JointPresent(b, j)) continue;
    const Eigen::Vector2d q = Eigen::Rotation2Dd(theta) * (b[j].head<2>() - cb) + ca + offset;
    c += w.weight(j) * (a[j].head<2>() - q).squaredNorm();
  }
  return c;
}

TEST(Alignment, WeightedClosedFormAngleAgreesWithBruteForce) {
  auto poses = MakeWalkingSkeleton(60, 0);
  std::mt19937 rng(3);
  for (int trial = 0; trial < 20; ++trial) {
    const JointWeights w = trial % 2 ? RandomWeights(trial) : BuiltInJointWeights("body-surface");
    Pose a = poses[rng() % 60];
    Pose b = Transform(poses[rng() % 60], Rz(0.3 * trial), Eigen::Vector3d(0.1 * trial, -0.2, 0));
    if (trial % 3 == 0) {
      a[rng() % 25] = Eigen::Vector3d::Constant(std::nan(""));
      b[rng() % 25] = Eigen::Vector3d::Constant(std::nan(""));
    }
    const YawAlignment t = AlignYaw(a, b, kMinCommonJoints, w);
    ASSERT_TRUE(t.valid);
    // Brute force: a 0.05 degree grid over the circle, then a 1e-6 rad grid around its best (the
    // cost is c0 - A cos(theta - phi): one minimum, so the fine grid brackets it).
    double best = 0, best_cost = 1e300;
    auto scan = [&](double from, double step, int count) {
      for (int i = 0; i < count; ++i) {
        const double th = from + step * i;
        const double c = WeightedSquaredCost(a, b, w, th);
        if (c < best_cost) { best_cost = c; best = th; }
      }
    };
    scan(-kPi, 2 * kPi / 7200, 7200);
    scan(best - 2 * kPi / 7200, 1e-6, static_cast<int>(4 * kPi / 7200 / 1e-6) + 1);
    EXPECT_NEAR(std::remainder(t.theta - best, 2 * kPi), 0.0, 1e-4) << trial;
    const double at_closed_form = WeightedSquaredCost(a, b, w, t.theta);
    EXPECT_LE(at_closed_form, best_cost + 1e-12) << trial;
    // The weighted centroids are the best translation: any floor offset costs more.
    for (const Eigen::Vector2d d : {Eigen::Vector2d(1e-3, 0), Eigen::Vector2d(0, -1e-3), Eigen::Vector2d(-7e-4, 7e-4)})
      EXPECT_GT(WeightedSquaredCost(a, b, w, t.theta, d), at_closed_form) << trial;
    // The uniform closed form minimises another cost: with these weights its angle is worse.
    const YawAlignment u = AlignYaw(a, b);
    EXPECT_GE(WeightedSquaredCost(a, b, w, u.theta), at_closed_form - 1e-15) << trial;
  }
}

TEST(Alignment, WeightedDistanceIsTheWeightedMeanOverTheCommonJoints) {
  const auto poses = MakeWalkingSkeleton(20, 0);
  Pose a = poses[3], b = Transform(poses[12], Rz(2.0), Eigen::Vector3d(0.5, 1.0, 0));
  for (int j : {0, 4, 7, 20}) a[j] = Eigen::Vector3d::Constant(std::nan(""));
  b[22] = Eigen::Vector3d::Constant(std::nan(""));
  for (const JointWeights& w : {BuiltInJointWeights("body-surface"), BuiltInJointWeights("segment-mass"), RandomWeights(9)}) {
    const YawAlignment t = AlignYaw(a, b, kMinCommonJoints, w);
    ASSERT_TRUE(t.valid);
    EXPECT_EQ(t.common_joints, 20);
    double sum = 0, ws = 0;
    for (int j = 0; j < kNumJoints; ++j) {
      if (!JointPresent(a, j) || !JointPresent(b, j)) continue;
      sum += w.weight(j) * (a[j] - t.Apply(b[j])).norm();
      ws += w.weight(j);
    }
    const double s = AlignedDistance(a, b, true, kMinCommonJoints, w);
    EXPECT_NEAR(s, 25.0 * sum / ws, 1e-12) << w.name();
    EXPECT_NEAR(AlignedDistance(a, b, true, kMinCommonJoints, Scaled(w, 1e6)), s, 1e-12) << w.name();
    EXPECT_NE(s, AlignedDistance(a, b));
    // Without alignment: the same weighted mean of the raw distances.
    double raw = 0;
    for (int j = 0; j < kNumJoints; ++j)
      if (JointPresent(a, j) && JointPresent(b, j)) raw += w.weight(j) * (a[j] - b[j]).norm();
    EXPECT_NEAR(AlignedDistance(a, b, false, kMinCommonJoints, w), 25.0 * raw / ws, 1e-12) << w.name();
  }
  // A rigid floor move and turn is still free under any weights.
  const Pose moved = Transform(poses[5], Rz(-2.5), Eigen::Vector3d(1.5, -0.7, 0));
  EXPECT_NEAR(AlignedDistance(poses[5], moved, true, kMinCommonJoints, RandomWeights(4)), 0.0, 1e-9);
}

// AlignedDistance takes the cosine and sine once instead of per joint (YawAlignment::Apply): the
// same operations in the same order, so exactly the bits of the per-joint form, for every weight
// set and with missing joints.
TEST(Alignment, DistanceIsBitForBitTheSumOverAppliedJoints) {
  const auto poses = MakeWalkingSkeleton(60, 5);
  std::mt19937 rng(11);
  std::uniform_real_distribution<double> yaw(-kPi, kPi), off(-2, 2);
  int checked = 0;
  for (const JointWeights& w : {UniformJointWeights(), BuiltInJointWeights("body-surface"), RandomWeights(3)}) {
    for (int f = 0; f + 7 < 60; f += 3) {
      Pose a = poses[static_cast<size_t>(f)];
      Pose b = Transform(poses[static_cast<size_t>(f + 7)], Rz(yaw(rng)), Eigen::Vector3d(off(rng), off(rng), 0));
      if (f % 2) a[static_cast<size_t>(f % kNumJoints)] = Eigen::Vector3d::Constant(std::nan(""));
      const YawAlignment t = AlignYaw(a, b, kMinCommonJoints, w);
      ASSERT_TRUE(t.valid);
      double sum = 0, ws = 0;
      for (int j = 0; j < kNumJoints; ++j) {
        if (!JointPresent(a, j) || !JointPresent(b, j)) continue;
        sum += w.relative(j) * (a[j] - t.Apply(b[j])).norm();
        ws += w.relative(j);
      }
      EXPECT_EQ(AlignedDistance(a, b, true, kMinCommonJoints, w), sum * kNumJoints / ws) << w.name() << " frame " << f;
      ++checked;
    }
  }
  EXPECT_GT(checked, 40);
}

TEST(Alignment, ZeroWeightJointsAreIgnoredAndUniformWeightsChangeNothing) {
  const auto poses = MakeWalkingSkeleton(20, 0);
  const JointWeights w = RandomWeights(5);  // joints 3, 10, 17, 24 weigh 0
  Pose a = poses[2], b = poses[9];
  const double s = AlignedDistance(a, b, true, kMinCommonJoints, w);
  const double theta = AlignYaw(a, b, kMinCommonJoints, w).theta;
  for (int j : {3, 10, 17, 24}) b[j] += Eigen::Vector3d(3.0, -2.0, 1.0);
  EXPECT_NEAR(AlignedDistance(a, b, true, kMinCommonJoints, w), s, 1e-12);
  EXPECT_NEAR(AlignYaw(a, b, kMinCommonJoints, w).theta, theta, 1e-12);
  // A zero-weight joint still counts towards min_common; only zero weights over J: undefined.
  std::array<double, kNumJoints> only_nose{};
  only_nose[0] = 1.0;
  const JointWeights nose("nose", "test", "test", only_nose);
  EXPECT_TRUE(std::isfinite(AlignedDistance(a, b, true, kMinCommonJoints, nose)));
  a[0] = Eigen::Vector3d::Constant(std::nan(""));
  EXPECT_TRUE(std::isnan(AlignedDistance(a, b, true, kMinCommonJoints, nose)));
  EXPECT_FALSE(AlignYaw(a, b, kMinCommonJoints, nose).valid);
  // Uniform weights, built in or by default: the unweighted numbers, exactly.
  const JointWeights uniform = BuiltInJointWeights("uniform");
  for (int f = 0; f < 20; ++f) {
    Pose c = poses[f];
    if (f % 4 == 0) c[f] = Eigen::Vector3d::Constant(std::nan(""));
    EXPECT_EQ(AlignedDistance(poses[0], c, true, kMinCommonJoints, uniform), AlignedDistance(poses[0], c));
    EXPECT_EQ(AlignYaw(poses[0], c, kMinCommonJoints, uniform).theta, AlignYaw(poses[0], c).theta);
  }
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

TEST(DistanceMatrix, WeightedFastKernelMatchesWeightedReference) {
  auto poses = MakeWalkingSkeleton(50, 5, 0.7);
  poses[10][3] = Eigen::Vector3d::Constant(std::nan(""));  // exercises the slow path
  const auto other = MakeWalkingSkeleton(40, 0, 2.0);
  for (const JointWeights& w : {BuiltInJointWeights("body-surface"), RandomWeights(11)}) {
    DistanceOptions o;
    o.weights = w;
    const MatrixRM self = DistanceMatrix(poses, poses, o), self_ref = DistanceMatrixReference(poses, poses, o);
    const MatrixRM ab = DistanceMatrix(poses, other, o), ab_ref = DistanceMatrixReference(poses, other, o);
    for (int i = 0; i < 50; ++i) {
      for (int j = 0; j < 50; ++j) {
        EXPECT_NEAR(self(i, j), self_ref(i, j), 1e-5 * (1 + self_ref(i, j))) << w.name();
        EXPECT_EQ(self(i, j), self(j, i));
      }
      for (int j = 0; j < 40; ++j) EXPECT_NEAR(ab(i, j), ab_ref(i, j), 1e-5 * (1 + ab_ref(i, j))) << w.name();
    }
    DistanceOptions uniform;
    uniform.weights = UniformJointWeights();
    EXPECT_GT((ab - DistanceMatrix(poses, other, uniform)).cwiseAbs().maxCoeff(), 1e-3) << w.name();
    o.align = false;
    EXPECT_LT((DistanceMatrix(poses, other, o) - DistanceMatrixReference(poses, other, o)).cwiseAbs().maxCoeff(), 1e-12);
  }
  // The built-in uniform set gives the bits of the default-constructed one, and the options'
  // default set is the config's (body-surface).
  DistanceOptions u, unweighted, body;
  u.weights = BuiltInJointWeights("uniform");
  unweighted.weights = UniformJointWeights();
  body.weights = BuiltInJointWeights("body-surface");
  const MatrixRM by_name = DistanceMatrix(poses, other, u), by_ctor = DistanceMatrix(poses, other, unweighted);
  for (int64_t k = 0; k < by_name.size(); ++k) EXPECT_EQ(by_name.data()[k], by_ctor.data()[k]);
  const MatrixRM by_default = DistanceMatrix(poses, other), body_by_name = DistanceMatrix(poses, other, body);
  for (int64_t k = 0; k < by_default.size(); ++k) EXPECT_EQ(by_default.data()[k], body_by_name.data()[k]);
}

// The kernel's column phase moves which lanes of which 32-column block hold a column; every lane
// computes alike, so Row gives DistanceMatrix's values bit for bit at every phase, over any range
// (blocks cut at either end, one column, incomplete frames on the slow path) and refuses a phase
// outside [0, 32).
TEST(DistanceMatrix, KernelRowsAreTheSameAtEveryColumnPhase) {
  auto poses = MakeWalkingSkeleton(100, 5, 0.7);
  poses[37][3] = Eigen::Vector3d::Constant(std::nan(""));
  const auto other = MakeWalkingSkeleton(77, 0, 2.0);
  DistanceOptions o;
  o.weights = BuiltInJointWeights("body-surface");
  const MatrixRM dense = DistanceMatrix(poses, other, o);
  std::vector<double> row(other.size());
  for (int phase : {0, 1, 4, 7, 31}) {
    const DistanceKernel kernel(poses, other, o, phase);
    for (int i : {0, 36, 37, 99}) {
      for (auto [j0, j1] : {std::pair{0, 77}, std::pair{3, 60}, std::pair{28, 29}, std::pair{25, 77}, std::pair{31, 64}}) {
        kernel.Row(i, j0, j1, row.data());
        for (int j = j0; j < j1; ++j) ASSERT_EQ(row[static_cast<size_t>(j - j0)], dense(i, j)) << phase << " " << i << " " << j;
      }
    }
  }
  EXPECT_THROW(DistanceKernel(poses, other, o, 32), Error);
  EXPECT_THROW(DistanceKernel(poses, other, o, -1), Error);
}

}  // namespace
}  // namespace sbmpd
