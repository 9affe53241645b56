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
  double sum = 0, wsum = 0;
  int n = 0;
  for (int j = 0; j < kNumJoints; ++j) {
    if (!JointPresent(a, j) || !JointPresent(b, j)) continue;
    const double w = weights.relative(j);
    sum += w * (a[j] - (align ? t.Apply(b[j]) : b[j])).norm();
    wsum += w;
    ++n;
  }
  if (n < min_common || n == 0 || !(wsum > 0)) return std::nan("");
  return sum * kNumJoints / wsum;
}

}  // namespace sbmpd
