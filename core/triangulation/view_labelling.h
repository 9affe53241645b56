// Whole-view left/right labelling (docs/triangulation.md "Mirrored views"). A 2D detector that
// reads a person seen from the front as seen from behind labels the whole view mirrored: every
// left joint as right. Confidence does not tell (MoveNet scores such views higher than correct
// ones), and the robust step cannot help when several views of a frame are mirrored at once. Per
// frame, this finds the labelling of the views that the other views agree with:
//
//  1. Labelled views: those with >= 2 complete left/right pairs (the keypoint model's "mirror"
//     pairs). Anchors: all of them up to kMaxAnchors; beyond that, kMaxAnchors views spread
//     around the performer (farthest-point sampling of the directions from the performer's
//     labelling-free centre, the mean of the self-mirror joints such as Neck and MidHip, to the
//     camera centres), starting with the view that sees the most paired joints.
//  2. For each pair of anchors a, b and each complete pair (l, r) seen by both: the two-view gap
//     g (the rays' closest-approach midpoint reprojected, in pixels, capped at C) of the labels as
//     they are, g(a.l, b.l) + g(a.r, b.r), and crossed, g(a.l, b.r) + g(a.r, b.l);
//     d_ab = crossed - as they are (> 0: a and b agree as detected).
//  3. The anchor labelling s (s_a = 1: mirrored) minimising
//        E(s) = sum_{a<b, s_a != s_b} d_ab + C * |s|
//     by exhaustive search (Gray code order, 2^K states, O(K) each; K <= 12 gives 4096 x 12);
//     the C per flipped view is the prior that a view is as detected and makes the labelling
//     that keeps more views as detected win a tie, since E without it is the same for s and its
//     complement.
//  4. Every paired joint triangulated robustly (TriangulateJoint) from the anchors as labelled;
//     then every view with paired joints is mirrored when its labels, swapped, fit those 3D points
//     better by more than C (the summed capped gaps, in pixels). If the anchors' labelling was
//     itself the mirror image of the truth, the views that fit better *as detected* are the
//     mirrored ones: of the two readings, the one that mirrors fewer views is taken.
//
// Cost per frame at V views: K(K-1)/2 anchor pairs x P pairs x 4 two-ray gaps, 2^K x K for the
// search, 2P robust triangulations from K rays, V x 2P point-to-ray gaps; no projection through
// the distortion model except in the 2P triangulations. The ray table is the one TriangulateFrame
// builds anyway. Measured against plain triangulation: core/triangulation/triangulation_bench.cc.
#pragma once

#include <cstdint>
#include <vector>

#include "core/triangulation/triangulation.h"

namespace sbmpd {

constexpr int kMaxAnchors = 12;

// The cameras (indices, ascending) whose views are mirrored. `rays` and `present` hold
// cameras.size() x kNumJoints entries (camera-major): the ray of each observation that passed
// min_confidence. options.mirror gives the pairs; options.max_reprojection_px sets C = 2x it
// (40 px when it is 0).
std::vector<int> FindMirroredViews(const std::vector<Camera>& cameras, const std::vector<RayObservation>& rays,
                                   const std::vector<uint8_t>& present, const TriangulationOptions& options);

}  // namespace sbmpd
