// A lower bound on the aligned frame distance S (method.md section 4) that needs no alignment:
// the yaw about Z and the floor translation that maps the weighted centroids onto each other
// change neither a joint's height z nor its floor-plane distance r from its frame's centroid, so
// ||a_j - T(b_j)|| >= sqrt((z_a - z_b)^2 + (r_a - r_b)^2) for every rotation, and
// LB = 25 sum_j w_j sqrt(dz_j^2 + dr_j^2) / sum_j w_j <= S for any weights. The temporal filter's
// weighted sum of LB bounds S' (its taps are positive and renormalised: S' is a weighted mean of
// S, between the smallest and the largest of its taps). Per-block summaries (each joint's range of
// z and r over a block of frames) bound every pair of two blocks at once: the exact search of
// issue 24 skips the tiles whose bound is above what any cut may cost.
//
// The centroid is over the joints two frames share, so a frame with a missing joint has no
// features of its own: its bound is 0 (never prunes). Only the aligned distance is bounded (with
// similarity.align = false the bound is 0 too).
#pragma once

#include <array>
#include <cstdint>
#include <vector>

#include "core/similarity/joint_weights.h"
#include "core/skeleton/skeleton.h"

namespace sbmpd {

struct BoundFeatures {
  std::array<double, kNumJoints> z{}, r{};  // height; floor distance from the weighted centroid
  bool complete = false;                     // all 25 joints present (else the bound is 0)
};

// The features of a frame, with the centroid weighted as AlignYaw weights it (relative weights).
BoundFeatures FrameBoundFeatures(const Pose& pose, const JointWeights& weights);
std::vector<BoundFeatures> FrameBoundFeatures(const std::vector<Pose>& poses, const JointWeights& weights);

// LB(a, b) <= AlignedDistance(a, b, true, min_common, weights) (0 when either frame is incomplete).
double DistanceLowerBound(const BoundFeatures& a, const BoundFeatures& b, const JointWeights& weights);

// Each joint's [min, max] of z and r over a block of frames; `complete` false when any frame of
// the block is incomplete (the block's bound is then 0).
struct BlockBounds {
  std::array<double, kNumJoints> z_min{}, z_max{}, r_min{}, r_max{};
  bool complete = false;
};
BlockBounds SummariseFrames(const std::vector<BoundFeatures>& frames, int64_t first, int64_t last_exclusive);
// The same summary of n poses, from their features one frame at a time (none kept: a long take's
// summaries cost 800 bytes per block, its features 408 bytes per frame).
BlockBounds SummarisePoses(const Pose* poses, int64_t n, const JointWeights& weights);

// A bound on DistanceLowerBound(a_i, b_j) for every frame i of block `a` and j of block `b`: per
// joint the smallest dz and dr the two ranges allow.
double BlockLowerBound(const BlockBounds& a, const BlockBounds& b, const JointWeights& weights);

// Upper bounds, the other side of the same geometry: whatever the yaw, joint j of the turned frame
// lies within r_a + r_b of joint j of the other on the floor once the centroids coincide, so its
// aligned distance is at most sqrt((r_a + r_b)^2 + dz^2); and the yaw minimises the weighted sum of
// squared residuals, which is at most its mean over all yaws, sum_j w_j (r_a^2 + r_b^2 + dz^2).
// UB, the smaller of the two bounds of S they give (lower_bound.cc), is >= S (grown by 1e-12;
// +inf when either frame or block is incomplete). The exact search uses it to skip, for the
// maximum of S', the tiles that cannot hold it.
double DistanceUpperBound(const BoundFeatures& a, const BoundFeatures& b, const JointWeights& weights);
double BlockUpperBound(const BlockBounds& a, const BlockBounds& b, const JointWeights& weights);

}  // namespace sbmpd
