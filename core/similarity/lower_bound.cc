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
double WeightedSum(const JointWeights& weights, Gap gap) {
  double sum = 0, wsum = 0;
  for (int j = 0; j < kNumJoints; ++j) {
    const double w = weights.relative(j);
    double dz = 0, dr = 0;
    gap(j, &dz, &dr);
    sum += w * std::sqrt(dz * dz + dr * dr);
    wsum += w;
  }
  if (!(wsum > 0)) return std::nan("");
  return sum * kNumJoints / wsum;
}

template <typename Gap>
double WeightedBound(const JointWeights& weights, Gap gap) {
  const double v = WeightedSum(weights, gap);
  return std::isnan(v) ? 0.0 : std::max(0.0, v * (1 - 1e-12));
}

// The smaller of two upper bounds, from per joint the floor radii r_a, r_b and the height gap dz
// (the largest a block allows): 25 sum_j w_j sqrt((r_a + r_b)^2 + dz^2) / sum_j w_j (each joint
// at its worst), and 25 sqrt(sum_j w_j (r_a^2 + r_b^2 + dz^2) / sum_j w_j): by Cauchy-Schwarz S is
// at most 25 sqrt(SSE / sum w), SSE = sum_j w_j |e_j|^2 of the aligned residuals, and the yaw
// minimises SSE, so SSE is at most its mean over all yaws, where the cross terms -2 p_j . R q_j
// vanish. Grown by 1e-12 for rounding.
template <typename Radii>
double WeightedUpperBound(const JointWeights& weights, Radii radii) {
  double worst = 0, sse = 0, wsum = 0;
  for (int j = 0; j < kNumJoints; ++j) {
    const double w = weights.relative(j);
    double ra = 0, rb = 0, dz = 0;
    radii(j, &ra, &rb, &dz);
    worst += w * std::sqrt((ra + rb) * (ra + rb) + dz * dz);
    sse += w * (ra * ra + rb * rb + dz * dz);
    wsum += w;
  }
  if (!(wsum > 0)) return std::numeric_limits<double>::infinity();
  return std::min(worst * kNumJoints / wsum, kNumJoints * std::sqrt(sse / wsum)) * (1 + 1e-12);
}

}  // namespace

double DistanceLowerBound(const BoundFeatures& a, const BoundFeatures& b, const JointWeights& weights) {
  if (!a.complete || !b.complete) return 0;
  return WeightedBound(weights, [&](int j, double* dz, double* dr) {
    *dz = a.z[j] - b.z[j];
    *dr = a.r[j] - b.r[j];
  });
}

namespace {

// The ranges of the features frame(first), ..., frame(last - 1) give (incomplete: no bound).
template <typename Frame>
BlockBounds Summarise(int64_t first, int64_t last_exclusive, Frame frame) {
  BlockBounds s;
  constexpr double kInf = std::numeric_limits<double>::infinity();
  s.z_min.fill(kInf);
  s.r_min.fill(kInf);
  s.z_max.fill(-kInf);
  s.r_max.fill(-kInf);
  if (first >= last_exclusive) return s;
  for (int64_t f = first; f < last_exclusive; ++f) {
    const BoundFeatures x = frame(f);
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

}  // namespace

BlockBounds SummariseFrames(const std::vector<BoundFeatures>& frames, int64_t first, int64_t last_exclusive) {
  return Summarise(first, last_exclusive, [&](int64_t f) { return frames[static_cast<size_t>(f)]; });
}

BlockBounds SummarisePoses(const Pose* poses, int64_t n, const JointWeights& weights) {
  return Summarise(0, n, [&](int64_t f) { return FrameBoundFeatures(poses[f], weights); });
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

namespace sbmpd {

double DistanceUpperBound(const BoundFeatures& a, const BoundFeatures& b, const JointWeights& weights) {
  if (!a.complete || !b.complete) return std::numeric_limits<double>::infinity();
  return WeightedUpperBound(weights, [&](int j, double* ra, double* rb, double* dz) {
    *ra = a.r[j];
    *rb = b.r[j];
    *dz = a.z[j] - b.z[j];
  });
}

double BlockUpperBound(const BlockBounds& a, const BlockBounds& b, const JointWeights& weights) {
  if (!a.complete || !b.complete) return std::numeric_limits<double>::infinity();
  return WeightedUpperBound(weights, [&](int j, double* ra, double* rb, double* dz) {
    *ra = a.r_max[j];
    *rb = b.r_max[j];
    *dz = std::max(a.z_max[j] - b.z_min[j], b.z_max[j] - a.z_min[j]);
  });
}

}  // namespace sbmpd
