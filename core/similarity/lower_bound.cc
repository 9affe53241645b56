#include "core/similarity/lower_bound.h"

#include <algorithm>
#include <cmath>
#include <limits>

namespace sbmpd {

BoundFeatures FrameBoundFeatures(const Pose& pose, const JointWeights& weights) {
  BoundFeatures f;
  double cx = 0, cy = 0, wsum = 0;
  for (int j = 0; j < kNumJoints; ++j) {
    if (!JointPresent(pose, j)) return f;  // incomplete: no features of its own
    const double w = weights.relative(j);
    cx += w * pose[j].x();
    cy += w * pose[j].y();
    wsum += w;
  }
  if (!(wsum > 0)) return f;
  cx /= wsum;
  cy /= wsum;
  for (int j = 0; j < kNumJoints; ++j) {
    f.z[j] = pose[j].z();
    f.r[j] = std::hypot(pose[j].x() - cx, pose[j].y() - cy);
  }
  f.complete = true;
  return f;
}

std::vector<BoundFeatures> FrameBoundFeatures(const std::vector<Pose>& poses, const JointWeights& weights) {
  std::vector<BoundFeatures> out;
  out.reserve(poses.size());
  for (const Pose& p : poses) out.push_back(FrameBoundFeatures(p, weights));
  return out;
}

namespace {

// 25 sum_j w_j sqrt(dz_j^2 + dr_j^2) / sum_j w_j, the sums in S's form (relative weights), shrunk
// by 1e-12 so that double rounding never puts it above the double S (AlignedDistance). The float
// kernel's S (DistanceKernel) differs from that by up to ~1e-6 relative: a search that prunes on
// this bound must compare it with a margin of that size.
template <typename Gap>
double WeightedBound(const JointWeights& weights, Gap gap) {
  double sum = 0, wsum = 0;
  for (int j = 0; j < kNumJoints; ++j) {
    const double w = weights.relative(j);
    double dz = 0, dr = 0;
    gap(j, &dz, &dr);
    sum += w * std::sqrt(dz * dz + dr * dr);
    wsum += w;
  }
  if (!(wsum > 0)) return 0;
  return std::max(0.0, sum * kNumJoints / wsum * (1 - 1e-12));
}

}  // namespace

double DistanceLowerBound(const BoundFeatures& a, const BoundFeatures& b, const JointWeights& weights) {
  if (!a.complete || !b.complete) return 0;
  return WeightedBound(weights, [&](int j, double* dz, double* dr) {
    *dz = a.z[j] - b.z[j];
    *dr = a.r[j] - b.r[j];
  });
}

BlockBounds SummariseFrames(const std::vector<BoundFeatures>& frames, int64_t first, int64_t last_exclusive) {
  BlockBounds s;
  constexpr double kInf = std::numeric_limits<double>::infinity();
  s.z_min.fill(kInf);
  s.r_min.fill(kInf);
  s.z_max.fill(-kInf);
  s.r_max.fill(-kInf);
  if (first >= last_exclusive) return s;
  for (int64_t f = first; f < last_exclusive; ++f) {
    const BoundFeatures& x = frames[static_cast<size_t>(f)];
    if (!x.complete) return BlockBounds{};
    for (int j = 0; j < kNumJoints; ++j) {
      s.z_min[j] = std::min(s.z_min[j], x.z[j]);
      s.z_max[j] = std::max(s.z_max[j], x.z[j]);
      s.r_min[j] = std::min(s.r_min[j], x.r[j]);
      s.r_max[j] = std::max(s.r_max[j], x.r[j]);
    }
  }
  s.complete = true;
  return s;
}

double BlockLowerBound(const BlockBounds& a, const BlockBounds& b, const JointWeights& weights) {
  if (!a.complete || !b.complete) return 0;
  // The gap between two intervals: 0 when they overlap.
  auto gap = [](double lo_a, double hi_a, double lo_b, double hi_b) { return std::max({0.0, lo_b - hi_a, lo_a - hi_b}); };
  return WeightedBound(weights, [&](int j, double* dz, double* dr) {
    *dz = gap(a.z_min[j], a.z_max[j], b.z_min[j], b.z_max[j]);
    *dr = gap(a.r_min[j], a.r_max[j], b.r_min[j], b.r_max[j]);
  });
}

}  // namespace sbmpd
