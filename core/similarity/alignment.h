// Frame distance after aligning two skeletons by a rotation about the up axis (Z) and a
// floor-plane translation (method.md section 4).
//
// Convention: the transform maps frame b onto frame a,
//   T(p') = Rz(theta) (p' - c_b) + c_a,
// with c_a, c_b the means of the common joints in x and y (z untouched) and Rz(theta) the
// counter-clockwise rotation about +Z. Minimising sum_j ||a_j - Rz b_j||^2 over the centred
// coordinates gives
//   theta = atan2( sum_j (y_j x'_j - x_j y'_j),  sum_j (x_j x'_j + y_j y'_j) ),
// the negative of method.md's expression, which rotates the other way (derived in
// docs/formats.md "Alignment"; checked against a brute-force search in alignment_test.cc).
#pragma once

#include <Eigen/Core>

#include "core/skeleton/skeleton.h"

namespace sbmpd {

struct YawAlignment {
  bool valid = false;       // false when fewer than min_common joints are present in both
  int common_joints = 0;    // |J|
  double theta = 0;         // radians, rotation applied to b
  Eigen::Vector2d centroid_a{0, 0}, centroid_b{0, 0};
  // Applies the alignment to a point of frame b (yaw_aligned_b_to_a).
  Eigen::Vector3d Apply(const Eigen::Vector3d& p_b) const;
};

constexpr int kMinCommonJoints = 10;

// Closed-form yaw alignment of b onto a over the joints present in both.
YawAlignment AlignYaw(const Pose& a, const Pose& b, int min_common = kMinCommonJoints);

// S(a, b) = (25 / |J|) * sum_{j in J} ||a_j - T(b_j)||, metres; NaN when |J| < min_common.
// With align = false, T is the identity (the "no alignment" ablation).
double AlignedDistance(const Pose& a, const Pose& b, bool align = true, int min_common = kMinCommonJoints);

}  // namespace sbmpd
