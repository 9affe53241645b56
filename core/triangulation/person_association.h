// Finding the performer among several detected people per view (bystanders, crew, reflections)
// and following them from frame to frame (issue 6). Ours, in the spirit of Pose2Sim's
// association (which triangulates a tracked keypoint for every combination of people across
// views and keeps the combination of least reprojection error): the full combination search is
// exponential in the number of views, so we hypothesise from pairs of views instead.
//
// Anchor joints (default Neck and MidHip) stand for a person.
// - Tracked frame: the performer's 3D anchors of the previous frame are projected into each view;
//   the candidate whose anchors lie nearest (mean pixel distance over the anchors both have) is
//   the performer in that view when within `gate_px`, else the view is dropped. The anchors are
//   then re-triangulated from the chosen views (robust, as in method.md section 3): the track.
// - Acquisition (first frame, or fewer than 2 views within the gate): for each pair of views
//   (at most `max_hypothesis_views` views, spread over the rig) and each pair of candidates, the
//   anchors are triangulated from the two rays; the hypothesis supported by the most views (a view
//   supports it when one of its candidates lies within the gate) wins, ties broken by the lower
//   mean anchor reprojection error; while a track lives, only hypotheses within
//   `reacquire_radius_m` of its anchors count (3D proximity). It is refined and used as in a
//   tracked frame.
// A bystander is never mixed into the skeleton: in each view one candidate at most is kept, and
// only when it agrees with the performer's 3D anchors. (A bystander seen by more views than the
// performer at acquisition would be taken for the performer: the rule needs the performer to be
// the person most views agree on.)
#pragma once

#include <array>
#include <vector>

#include <Eigen/Core>

#include "core/camera/camera.h"
#include "core/keypoints/openpose_json.h"
#include "core/triangulation/triangulation.h"

namespace sbmpd {

struct AssociationOptions {
  // A view's candidate is the performer when its anchors reproject within this of the performer's
  // 3D anchors. Default 40 px: twice the robust triangulation bound (20 px), so noisy but genuine
  // detections pass, while a bystander (>= ~0.5 m away: >= 200 px at 3 m with f ~ 1700 px) fails.
  double gate_px = 40.0;
  // A track not seen for more frames than this is dropped (the next frame acquires anew).
  int max_track_gap = 30;
  // While a track lives, acquisition only accepts a hypothesis within this distance (metres, mean
  // over the anchors) of where the performer was last seen, so a bystander left alone in the
  // scene is not taken for the performer. 1 m: ~1 s of walking.
  double reacquire_radius_m = 1.0;
  int max_hypothesis_views = 12;
  std::vector<int> anchor_joints = {1, 8};  // BODY_25 Neck, MidHip
};

// The performer's 3D anchors (NaN = unknown), one per AssociationOptions::anchor_joints entry.
struct PerformerTrack {
  bool valid = false;
  std::vector<Eigen::Vector3d> anchors_in_world;
  int frames_since_seen = 0;
};

struct PerformerSelection {
  std::vector<PersonKeypoints> detections;  // one per camera: the performer, or empty
  std::vector<int> chosen;                  // per camera: index into people[camera], or -1
  bool found = false;                       // the performer was located in >= 2 views
  bool acquired = false;                    // by the acquisition search (not by the track)
};

// Picks the performer in each view of one frame. `people[c]` are camera c's candidates (BODY_25).
// Updates `track` (found: anchors re-triangulated; not found: frames_since_seen grows, and the
// track is dropped after max_track_gap frames).
PerformerSelection SelectPerformer(const std::vector<Camera>& cameras,
                                   const std::vector<std::vector<PersonKeypoints>>& people,
                                   const TriangulationOptions& triangulation, const AssociationOptions& options,
                                   PerformerTrack* track);

// Updates `track` from a pose triangulated without association (a frame where every view held
// one person at most): the anchors present become the track.
void UpdateTrackFromPose(const Pose& pose, const AssociationOptions& options, PerformerTrack* track);

}  // namespace sbmpd
