// Finding the performer among several detected people per view (bystanders, crew, reflections)
// and following them from frame to frame (issue 6). Ours, in the spirit of Pose2Sim's
// association (which triangulates a tracked keypoint for every combination of people across
// views and keeps the combination of least reprojection error): the full combination search is
// exponential in the number of views, so we hypothesise from pairs of views instead.
//
// Anchor joints (default Neck and MidHip) stand for a person.
// - Tracked frame (the performer was found in the previous frame): their 3D anchors of that
//   frame are projected into each view; the candidate whose anchors lie nearest (mean pixel
//   distance over the anchors both have) is the performer in that view when within `gate_px`,
//   else the view is dropped. The anchors are then re-triangulated from the chosen views (robust,
//   as in method.md section 3): the track.
// - Acquisition (first frame, the performer missed in the previous frame, or fewer than 2 views
//   within the gate): for each pair of views (at most `max_hypothesis_views` views, spread over
//   the rig) and each pair of candidates, the
//   anchors are triangulated from the two rays; a hypothesis' support is the number of views with
//   a candidate within the gate of it. While a track lives, only hypotheses within
//   `reacquire_radius_m` of its anchors count (3D proximity), and the best supported wins.
//   At first acquisition (no live track) the performer is the person seen by the most views
//   *near the capture volume's centre*: when some hypothesis stands near it, only those count.
//   "Near": the mean of the hypothesis' anchors lies within `acquisition_radius_m` of the centre,
//   horizontally (world Z up, method.md). The centre is the user's `performer_floor_hint` when
//   given (the user names the performer by where they stand), else CaptureVolumeCentre(cameras),
//   the point the cameras look at. When no hypothesis stands near it (or the rig has no common
//   look-at point) the best supported one anywhere wins. Ties: the lower mean anchor reprojection
//   error. The winner is refined and used as in a tracked frame.
// A bystander is never mixed into the skeleton: in each view one candidate at most is kept, and
// only when it agrees with the performer's 3D anchors. A bystander seen by more views than the
// performer is not taken for them at first acquisition as long as the bystander stands outside
// the central disc and the performer inside it (or the user names the performer).
#pragma once

#include <array>
#include <optional>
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
  double gate_px = 40.0;  // triangulation.association_px
  // A track not seen for more frames than this is dropped (the next frame acquires anew).
  int max_track_gap = 30;
  // While a track lives, acquisition only accepts a hypothesis within this distance (metres, mean
  // over the anchors) of where the performer was last seen, so a bystander left alone in the
  // scene is not taken for the performer. 1 m: ~1 s of walking.
  double reacquire_radius_m = 1.0;
  // First acquisition: a hypothesis is near the volume's centre (or the hint) when its anchors'
  // mean lies within this horizontal distance of it. 1.4 m: the radius of the studio's capture
  // volume (2.8 m across, rigs/studio53.json); a person further out stands outside the volume.
  double acquisition_radius_m = 1.4;  // triangulation.acquisition_radius_m
  // The user naming the performer: where they stand at first acquisition (world x, y, metres);
  // replaces the volume's centre in the rule above (also when a dropped track is acquired anew,
  // so it names where the performer is when they appear). Unset: the volume's centre.
  std::optional<Eigen::Vector2d> performer_floor_hint;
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

// The capture volume's centre: the point nearest (least squares) to every camera's optical axis,
// i.e. the cameras' common look-at point; nullopt for fewer than 2 cameras or (nearly) parallel
// axes, where there is none.
std::optional<Eigen::Vector3d> CaptureVolumeCentre(const std::vector<Camera>& cameras);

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

// Several performers (issue 26, `sbmpd triangulate --people N`): one track each, with the
// anchors' velocity (metres a frame, NaN while unknown) to predict where they are next.
struct PeopleTrack {
  PerformerTrack track;
  std::vector<Eigen::Vector3d> velocity;
};

// Picks every tracked performer in each view of one frame, a candidate going to one performer at
// most. First the performers seen in the previous frame: their anchors, moved on by their
// velocity, are projected into each view, and per view the (performer, candidate) pairs within
// the gate are taken in increasing distance, so two performers passing each other keep their own
// candidates in a view where they overlap. Then each performer not found (never seen, lost, or in
// fewer than 2 views) is acquired among the candidates left, in index order, as SelectPerformer
// acquires (while a track lives, within reacquire_radius_m of where it was last seen; a new
// performer is the best supported hypothesis, near the volume's centre first). Selections and
// tracks are index for index; the frame's candidates a performer took are its `chosen`. With
// `max_tracks` above the tracks' number (`--people auto`), the candidates left then make new
// performers, each matched in 3 views or more, appended to `tracks` until none is found or there
// are max_tracks.
std::vector<PerformerSelection> SelectPeople(const std::vector<Camera>& cameras,
                                             const std::vector<std::vector<PersonKeypoints>>& people,
                                             const TriangulationOptions& triangulation,
                                             const AssociationOptions& options, std::vector<PeopleTrack>* tracks,
                                             int max_tracks = 0);

}  // namespace sbmpd
