#include "core/similarity/alignment.h"

#include <cmath>

namespace sbmpd {

Eigen::Vector3d YawAlignment::Apply(const Eigen::Vector3d& p) const {
  const double c = std::cos(theta), s = std::sin(theta);
  const double x = p.x() - centroid_b.x(), y = p.y() - centroid_b.y();
  return {c * x - s * y + centroid_a.x(), s * x + c * y + centroid_a.y(), p.z()};
}

YawAlignment AlignYaw(const Pose& a, const Pose& b, int min_common) {
  YawAlignment out;
  Eigen::Vector2d ca(0, 0), cb(0, 0);
  int n = 0;
  for (int j = 0; j < kNumJoints; ++j) {
    if (!JointPresent(a, j) || !JointPresent(b, j)) continue;
    ca += a[j].head<2>();
    cb += b[j].head<2>();
    ++n;
  }
  out.common_joints = n;
  if (n < min_common || n == 0) return out;
  ca /= n;
  cb /= n;
  double sxx = 0, sxy = 0;
  for (int j = 0; j < kNumJoints; ++j) {
    if (!JointPresent(a, j) || !JointPresent(b, j)) continue;
    const double x = a[j].x() - ca.x(), y = a[j].y() - ca.y();
    const double xp = b[j].x() - cb.x(), yp = b[j].y() - cb.y();
    sxx += x * xp + y * yp;
    sxy += y * xp - x * yp;
  }
  out.valid = true;
  out.theta = std::atan2(sxy, sxx);
  out.centroid_a = ca;
  out.centroid_b = cb;
  return out;
}

double AlignedDistance(const Pose& a, const Pose& b, bool align, int min_common) {
  YawAlignment t;
  if (align) {
    t = AlignYaw(a, b, min_common);
    if (!t.valid) return std::nan("");
  }
  double sum = 0;
  int n = 0;
  for (int j = 0; j < kNumJoints; ++j) {
    if (!JointPresent(a, j) || !JointPresent(b, j)) continue;
    sum += (a[j] - (align ? t.Apply(b[j]) : b[j])).norm();
    ++n;
  }
  if (n < min_common || n == 0) return std::nan("");
  return sum * kNumJoints / n;
}

}  // namespace sbmpd
