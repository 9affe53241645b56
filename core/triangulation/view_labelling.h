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
//  5. With options.pair_labelling, each left/right pair on its own after that: steps 2 and 4 over
//     that pair only, from the whole-view labels, with a local search (the single anchor flip that
//     lowers E most, while one does; C per pair flipped away from the view's label) in place of
//     step 3's exhaustive one. For views a detector mislabelled in part (its legs, say), which a
//     whole-view decision leaves as they are.
//
// Cost per frame at V views, twice over (whole views, then the P pairs one by one): K(K-1)/2 anchor
// pairs x P pairs x 4 two-ray gaps, 2P robust triangulations from K rays, V x 2P point-to-ray gaps;
// plus 2^K x K for the whole-view search when some d_ab < 0, and K^2 per step of the pairs' local
// search. No projection through the lens model: gaps are f x distance / depth on the ray table
// TriangulateFrame builds anyway. Measured against plain triangulation (1.8x on clean views at 53
// cameras, docs/triangulation.md): core/triangulation/triangulation_bench.cc.
#pragma once

#include <cstdint>
#include <utility>
#include <vector>

#include "core/triangulation/triangulation.h"

namespace sbmpd {

constexpr int kMaxAnchors = 12;

struct ViewLabels {
  std::vector<int> flipped_views;                 // cameras whose whole view is mirrored (ascending)
  std::vector<std::pair<int, int>> flipped_pairs;  // (camera, the pair's first joint in BODY_25 order) of single pairs mirrored after
  // cameras x kNumJoints (camera-major), or empty when nothing is mirrored: 1 where the joint
  // takes its mirror image's observation.
  std::vector<uint8_t> swap;
};

// The labelling of one frame. `rays` and `present` hold cameras.size() x kNumJoints entries
// (camera-major): the ray of each observation that passed min_confidence. options.mirror gives
// the pairs; options.max_reprojection_px sets C = 2x it (40 px when it is 0).
ViewLabels LabelViews(const std::vector<Camera>& cameras, const std::vector<RayObservation>& rays,
                      const std::vector<uint8_t>& present, const TriangulationOptions& options);

}  // namespace sbmpd
