#include "core/similarity/alignment.h"

#include <cmath>

namespace sbmpd {

Eigen::Vector3d YawAlignment::Apply(const Eigen::Vector3d& p) const {
  const double c = std::cos(theta), s = std::sin(theta);
  const double x = p.x() - centroid_b.x(), y = p.y() - centroid_b.y();
  return {c * x - s * y + centroid_a.x(), s * x + c * y + centroid_a.y(), p.z()};
}

// The relative weights (w_j / max w, exactly 1 when uniform) are used throughout: every formula is
// invariant to the scale of the weights, and with uniform weights each product below is exact, so
// the result is bit-identical to the unweighted sums.
YawAlignment AlignYaw(const Pose& a, const Pose& b, int min_common, const JointWeights& weights) {
  YawAlignment out;
  Eigen::Vector2d ca(0, 0), cb(0, 0);
  double wsum = 0;
  int n = 0;
  for (int j = 0; j < kNumJoints; ++j) {
    if (!JointPresent(a, j) || !JointPresent(b, j)) continue;
    const double w = weights.relative(j);
    ca += w * a[j].head<2>();
    cb += w * b[j].head<2>();
    wsum += w;
    ++n;
  }
  out.common_joints = n;
  if (n < min_common || n == 0 || !(wsum > 0)) return out;
  ca /= wsum;
  cb /= wsum;
  double sxx = 0, sxy = 0;
  for (int j = 0; j < kNumJoints; ++j) {
    if (!JointPresent(a, j) || !JointPresent(b, j)) continue;
    const double w = weights.relative(j);
    const double x = a[j].x() - ca.x(), y = a[j].y() - ca.y();
    const double xp = b[j].x() - cb.x(), yp = b[j].y() - cb.y();
    sxx += w * (x * xp + y * yp);
    sxy += w * (y * xp - x * yp);
  }
  out.valid = true;
  out.theta = std::atan2(sxy, sxx);
  out.centroid_a = ca;
  out.centroid_b = cb;
  return out;
}

double AlignedDistance(const Pose& a, const Pose& b, bool align, int min_common, const JointWeights& weights) {
  YawAlignment t;
  if (align) {
    t = AlignYaw(a, b, min_common, weights);
    if (!t.valid) return std::nan("");
  }
  // YawAlignment::Apply's arithmetic with its cosine and sine taken once, not per joint (the same
  // operations in the same order: the same bits, several times faster).
  const double c = align ? std::cos(t.theta) : 1.0, s = align ? std::sin(t.theta) : 0.0;
  double sum = 0, wsum = 0;
  int n = 0;
  for (int j = 0; j < kNumJoints; ++j) {
    if (!JointPresent(a, j) || !JointPresent(b, j)) continue;
    const double w = weights.relative(j);
    const Eigen::Vector3d& p = b[j];
    Eigen::Vector3d mapped = p;
    if (align) {
      const double x = p.x() - t.centroid_b.x(), y = p.y() - t.centroid_b.y();
      mapped = {c * x - s * y + t.centroid_a.x(), s * x + c * y + t.centroid_a.y(), p.z()};
    }
    sum += w * (a[j] - mapped).norm();
    wsum += w;
    ++n;
  }
  if (n < min_common || n == 0 || !(wsum > 0)) return std::nan("");
  return sum * kNumJoints / wsum;
}

}  // namespace sbmpd
