#include "core/similarity/lower_bound.h"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <random>

#include "core/similarity/alignment.h"
#include "core/similarity/temporal_filter.h"
#include "core/synthetic/synthetic.h"

namespace sbmpd {
namespace {

// A pose turned about Z by `yaw` and moved on the floor by (dx, dy): the alignment undoes both.
Pose Moved(const Pose& p, double yaw, double dx, double dy) {
  Pose out = p;
  const double c = std::cos(yaw), s = std::sin(yaw);
  for (int j = 0; j < kNumJoints; ++j)
    out[j] = Eigen::Vector3d(c * p[j].x() - s * p[j].y() + dx, s * p[j].x() + c * p[j].y() + dy, p[j].z());
  return out;
}

std::vector<Pose> Noisy(std::vector<Pose> poses, unsigned seed, double sigma) {
  std::mt19937 rng(seed);
  std::normal_distribution<double> n(0, sigma);
  for (Pose& p : poses)
    for (int j = 0; j < kNumJoints; ++j) p[j] += Eigen::Vector3d(n(rng), n(rng), n(rng));
  return poses;
}

// Calls f(i, j, S, LB, UB) for every frame pair of a and b with weights w (S the double aligned
// distance); returns the mean of ratio(S, LB, UB) over the pairs.
template <typename F, typename Ratio>
double ForEveryPair(const std::vector<Pose>& a, const std::vector<Pose>& b, const JointWeights& w, F f, Ratio ratio) {
  const auto fa = FrameBoundFeatures(a, w), fb = FrameBoundFeatures(b, w);
  double sum = 0;
  for (size_t i = 0; i < a.size(); ++i)
    for (size_t j = 0; j < b.size(); ++j) {
      const double s = AlignedDistance(a[i], b[j], true, kMinCommonJoints, w);
      const double lb = DistanceLowerBound(fa[i], fb[j], w), ub = DistanceUpperBound(fa[i], fb[j], w);
      f(i, j, s, lb, ub);
      sum += ratio(s, lb, ub);
    }
  return sum / static_cast<double>(a.size() * b.size());
}

// Issue 24: LB <= S on every pair (never above it), whatever the weights; it ignores yaw and floor
// offset as S does; and it is tight enough to matter (on a walk against a turned, moved walk).
TEST(LowerBound, NeverAboveTheAlignedDistance) {
  const auto a = Noisy(MakeWalkingSkeleton(120, 10, 0.0), 1, 0.01);
  auto b = Noisy(MakeWalkingSkeleton(90, 0, 1.3), 2, 0.01);
  for (Pose& p : b) p = Moved(p, 0.7, 0.4, -1.1);
  for (const JointWeights& w : {UniformJointWeights(), BuiltInJointWeights("body-surface"),
                                BuiltInJointWeights("segment-mass")}) {
    const auto fa = FrameBoundFeatures(a, w), fb = FrameBoundFeatures(b, w);
    const double mean = ForEveryPair(a, b, w, [&](size_t i, size_t j, double s, double lb, double) {
      ASSERT_LE(lb, s) << w.name() << " " << i << " " << j;
      ASSERT_GE(lb, 0.0);
    }, [](double s, double lb, double) { return lb / s; });
    // Mean LB / S measured 0.581 (uniform), 0.550 (body-surface), 0.565 (segment-mass) on these
    // clips; asserted above 0.45 (a bound of 0 everywhere would pass the first check and prune
    // nothing).
    EXPECT_GT(mean, 0.45) << w.name();
    // Turning and moving a frame changes neither its features nor its bound.
    const BoundFeatures moved = FrameBoundFeatures(Moved(b[5], -2.0, 3.0, 1.0), w);
    EXPECT_NEAR(DistanceLowerBound(fa[7], moved, w), DistanceLowerBound(fa[7], fb[5], w), 1e-12);
  }
}

TEST(LowerBound, AMissingJointGivesNoBound) {
  auto a = MakeWalkingSkeleton(3, 0, 0.0);
  const auto b = MakeWalkingSkeleton(3, 0, 2.0);
  a[1][4] = Eigen::Vector3d::Constant(std::nan(""));
  const auto fa = FrameBoundFeatures(a, UniformJointWeights()), fb = FrameBoundFeatures(b, UniformJointWeights());
  EXPECT_FALSE(fa[1].complete);
  EXPECT_EQ(DistanceLowerBound(fa[1], fb[0], UniformJointWeights()), 0.0);
  EXPECT_FALSE(SummariseFrames(fa, 0, 3).complete);
  EXPECT_EQ(BlockLowerBound(SummariseFrames(fa, 0, 3), SummariseFrames(fb, 0, 3), UniformJointWeights()), 0.0);
}

// A block's bound is below the bound of every pair it covers, and the filter's weighted sum of
// the pair bounds is below the filtered S (the taps are positive).
TEST(LowerBound, BlocksAndTheTemporalFilterKeepTheBound) {
  const JointWeights w = BuiltInJointWeights("body-surface");
  const auto a = Noisy(MakeWalkingSkeleton(64, 0, 0.0), 3, 0.02);
  auto b = Noisy(MakeWalkingSkeleton(64, 20, 2.5), 4, 0.02);
  for (int f = 32; f < 64; ++f)  // the second half on a 0.3 m step: those blocks' heights cannot overlap
    for (int j = 0; j < kNumJoints; ++j) b[static_cast<size_t>(f)][j].z() += 0.3;
  const auto fa = FrameBoundFeatures(a, w), fb = FrameBoundFeatures(b, w);
  MatrixRM S(64, 64), L(64, 64);
  for (int i = 0; i < 64; ++i)
    for (int j = 0; j < 64; ++j) {
      S(i, j) = AlignedDistance(a[i], b[j], true, kMinCommonJoints, w);
      L(i, j) = DistanceLowerBound(fa[i], fb[j], w);
    }
  int positive_blocks = 0;
  for (int bi = 0; bi < 64; bi += 16)
    for (int bj = 0; bj < 64; bj += 16) {
      const double block = BlockLowerBound(SummariseFrames(fa, bi, bi + 16), SummariseFrames(fb, bj, bj + 16), w);
      positive_blocks += block > 0;
      for (int i = bi; i < bi + 16; ++i)
        for (int j = bj; j < bj + 16; ++j) ASSERT_LE(block, L(i, j)) << bi << " " << bj;
    }
  EXPECT_GT(positive_blocks, 0);
  const MatrixRM Sf = TemporalFilter(S, 2), Lf = TemporalFilter(L, 2);
  for (int64_t k = 0; k < Sf.size(); ++k)
    if (std::isfinite(Sf.data()[k])) ASSERT_LE(Lf.data()[k], Sf.data()[k] * (1 + 1e-12)) << k;
}

// The upper bound: UB >= S on every pair, whatever the weights, a block's UB above every pair's,
// +inf for a missing joint; and finite and not absurdly loose (it decides which tiles the exact
// search computes for the maximum of S').
TEST(UpperBound, NeverBelowTheAlignedDistance) {
  const auto a = Noisy(MakeWalkingSkeleton(96, 10, 0.0), 5, 0.01);
  auto b = Noisy(MakeWalkingSkeleton(80, 0, 1.3), 6, 0.01);
  for (Pose& p : b) p = Moved(p, -1.9, 2.0, 0.5);
  for (int f = 40; f < 80; ++f)  // a crouch: lower and wider
    for (int j = 0; j < kNumJoints; ++j) {
      b[static_cast<size_t>(f)][j].z() *= 0.6;
      b[static_cast<size_t>(f)][j].x() *= 1.4;
    }
  for (const JointWeights& w : {UniformJointWeights(), BuiltInJointWeights("body-surface"),
                                BuiltInJointWeights("segment-mass")}) {
    const auto fa = FrameBoundFeatures(a, w), fb = FrameBoundFeatures(b, w);
    const double mean = ForEveryPair(a, b, w, [&](size_t i, size_t j, double s, double, double ub) {
      ASSERT_GE(ub, s) << w.name() << " " << i << " " << j;
    }, [](double s, double, double ub) { return s / ub; });
    // Mean S / UB measured 0.605 (uniform), 0.623 (body-surface), 0.618 (segment-mass) here; a bound
    // of +inf would pass the first check and skip nothing.
    EXPECT_GT(mean, 0.3) << w.name();
    for (int bi = 0; bi + 16 <= 96; bi += 16)
      for (int bj = 0; bj + 16 <= 80; bj += 16) {
        const double block = BlockUpperBound(SummariseFrames(fa, bi, bi + 16), SummariseFrames(fb, bj, bj + 16), w);
        for (int i = bi; i < bi + 16; ++i)
          for (int j = bj; j < bj + 16; ++j) ASSERT_GE(block, DistanceUpperBound(fa[i], fb[j], w)) << bi << " " << bj;
      }
  }
  auto c = a;
  c[2][7] = Eigen::Vector3d::Constant(std::nan(""));
  const auto fc = FrameBoundFeatures(c, UniformJointWeights()), fa = FrameBoundFeatures(a, UniformJointWeights());
  EXPECT_EQ(DistanceUpperBound(fc[2], fa[0], UniformJointWeights()), std::numeric_limits<double>::infinity());
  EXPECT_EQ(BlockUpperBound(SummariseFrames(fc, 0, 4), SummariseFrames(fa, 0, 4), UniformJointWeights()),
            std::numeric_limits<double>::infinity());
}

}  // namespace
}  // namespace sbmpd
