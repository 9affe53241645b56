// Frame distance after aligning two skeletons by a rotation about the up axis (Z) and a
// floor-plane translation (method.md section 4), with per-joint weights w_j (Kovar & Gleicher's
// weighted alignment and distance; docs/joint-weights.md).
//
// Convention: the transform maps frame b onto frame a,
//   T(p') = Rz(theta) (p' - c_b) + c_a,
// with c_a, c_b the w-weighted means of the common joints in x and y (z untouched) and Rz(theta)
// the counter-clockwise rotation about +Z. Minimising sum_j w_j ||a_j - Rz b_j||^2 over the centred
// coordinates gives
//   theta = atan2( sum_j w_j (y_j x'_j - x_j y'_j),  sum_j w_j (x_j x'_j + y_j y'_j) ),
// the negative of method.md's expression, which rotates the other way (derived in
// docs/joint-weights.md; checked against a brute-force search in alignment_test.cc).
#pragma once

#include <Eigen/Core>

#include "core/similarity/joint_weights.h"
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

// similarity.min_common_joints, the default of the functions below.
inline constexpr int kMinCommonJoints = 10;

// Closed-form weighted yaw alignment of b onto a over the joints J present in both; invalid when
// |J| < min_common or the weights of J sum to 0.
YawAlignment AlignYaw(const Pose& a, const Pose& b, int min_common = kMinCommonJoints,
                      const JointWeights& weights = UniformJointWeights());

// S(a, b) = 25 * sum_{j in J} w_j ||a_j - T(b_j)|| / sum_{j in J} w_j, metres (25 times the
// weighted mean joint distance; uniform weights give (25 / |J|) * sum_{j in J} ||a_j - T(b_j)||);
// NaN when |J| < min_common or the weights of J sum to 0. With align = false, T is the identity
// (the "no alignment" ablation).
double AlignedDistance(const Pose& a, const Pose& b, bool align = true, int min_common = kMinCommonJoints,
                       const JointWeights& weights = UniformJointWeights());

}  // namespace sbmpd
