#include "core/triangulation/person_association.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <tuple>

namespace sbmpd {
namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

bool Usable(const PersonKeypoints& p, int joint, double min_confidence) {
  if (p.size() <= static_cast<size_t>(joint)) return false;
  const double c = p[static_cast<size_t>(joint)].confidence;
  return c > 0.0 && c >= min_confidence;
}

// Mean pixel distance between a candidate's anchors and the projections of the 3D anchors, over
// the anchors both have; infinity when they share none.
double AnchorError(const Camera& cam, const PersonKeypoints& person, const std::vector<Eigen::Vector3d>& anchors,
                   const AssociationOptions& options, double min_confidence) {
  double sum = 0;
  int n = 0;
  for (size_t a = 0; a < options.anchor_joints.size(); ++a) {
    const int j = options.anchor_joints[a];
    if (!anchors[a].allFinite() || !Usable(person, j, min_confidence)) continue;
    Eigen::Vector2d px;
    if (!ProjectToPixel(cam, anchors[a], &px)) return kInf;  // behind this camera: not the same person
    sum += (px - person[static_cast<size_t>(j)].pixel).norm();
    ++n;
  }
  return n ? sum / n : kInf;
}

// Per camera, the candidate nearest the anchors (within the gate) or -1; returns how many views
// were matched and the sum of their errors.
int MatchViews(const std::vector<Camera>& cameras, const std::vector<std::vector<PersonKeypoints>>& people,
               const std::vector<Eigen::Vector3d>& anchors, const AssociationOptions& options, double min_confidence,
               std::vector<int>* chosen, double* error_sum) {
  int matched = 0;
  *error_sum = 0;
  chosen->assign(people.size(), -1);
  for (size_t c = 0; c < people.size() && c < cameras.size(); ++c) {
    double best = kInf;
    for (size_t p = 0; p < people[c].size(); ++p) {
      const double e = AnchorError(cameras[c], people[c][p], anchors, options, min_confidence);
      if (e < best) {
        best = e;
        (*chosen)[c] = static_cast<int>(p);
      }
    }
    if (best <= options.gate_px) {
      ++matched;
      *error_sum += best;
    } else {
      (*chosen)[c] = -1;
    }
  }
  return matched;
}

// Re-triangulates the anchors from the chosen candidates. Returns how many anchors were solved.
int TriangulateAnchors(const std::vector<Camera>& cameras, const std::vector<std::vector<PersonKeypoints>>& people,
                       const std::vector<int>& chosen, const TriangulationOptions& triangulation,
                       const AssociationOptions& options, std::vector<Eigen::Vector3d>* anchors) {
  int solved = 0;
  std::vector<RayObservation> rays;
  for (size_t a = 0; a < options.anchor_joints.size(); ++a) {
    const int j = options.anchor_joints[a];
    rays.clear();
    for (size_t c = 0; c < chosen.size(); ++c) {
      if (chosen[c] < 0) continue;
      const PersonKeypoints& p = people[c][static_cast<size_t>(chosen[c])];
      if (Usable(p, j, triangulation.min_confidence)) rays.push_back(MakeRay(cameras, static_cast<int>(c), p[static_cast<size_t>(j)]));
    }
    const JointTriangulation jt = TriangulateJoint(cameras, rays, triangulation);
    if (jt.status == JointStatus::kOk) {
      (*anchors)[a] = jt.point_in_world;
      ++solved;
    } else {
      (*anchors)[a] = Eigen::Vector3d::Constant(std::nan(""));
    }
  }
  return solved;
}

// Refines `anchors` from the views `chosen` picked, then matches once more against the refined
// anchors, keeping that when it still finds 2 views.
void RefineAndRematch(const std::vector<Camera>& cameras, const std::vector<std::vector<PersonKeypoints>>& people,
                      const TriangulationOptions& triangulation, const AssociationOptions& options,
                      std::vector<int>* chosen, std::vector<Eigen::Vector3d>* anchors) {
  std::vector<Eigen::Vector3d> refined(options.anchor_joints.size());
  if (TriangulateAnchors(cameras, people, *chosen, triangulation, options, &refined) > 0) {
    std::vector<int> rechosen;
    double err = 0;
    if (MatchViews(cameras, people, refined, options, triangulation.min_confidence, &rechosen, &err) >= 2) {
      *chosen = rechosen;
      *anchors = refined;
      TriangulateAnchors(cameras, people, *chosen, triangulation, options, &refined);
      for (size_t a = 0; a < refined.size(); ++a) if (refined[a].allFinite()) (*anchors)[a] = refined[a];
    }
  }
}

// Mean distance between the anchors both sets have; infinity when none.
double AnchorDistance(const std::vector<Eigen::Vector3d>& a, const std::vector<Eigen::Vector3d>& b) {
  double sum = 0;
  int n = 0;
  for (size_t i = 0; i < a.size() && i < b.size(); ++i) {
    if (!a[i].allFinite() || !b[i].allFinite()) continue;
    sum += (a[i] - b[i]).norm();
    ++n;
  }
  return n ? sum / n : kInf;
}

// Horizontal distance (world XY) from the mean of the solved anchors to `centre`; infinity when
// no anchor is solved.
double HorizontalDistance(const std::vector<Eigen::Vector3d>& anchors, const Eigen::Vector2d& centre) {
  Eigen::Vector2d sum(0, 0);
  int n = 0;
  for (const auto& a : anchors) {
    if (!a.allFinite()) continue;
    sum += a.head<2>();
    ++n;
  }
  return n ? (sum / n - centre).norm() : kInf;
}

// The best hypothesis seen so far: most support, then least mean anchor reprojection error.
struct Best {
  int support = 1;
  double error = kInf;
  bool have = false;
  std::vector<Eigen::Vector3d> anchors;
  void Offer(int s, double e, const std::vector<Eigen::Vector3d>& a) {
    if (s > support || (s == support && e < error)) {
      support = s;
      error = e;
      anchors = a;
      have = true;
    }
  }
};

// Acquisition: the best 2-view hypothesis by the rule in the header. Returns false when none has
// support >= 2.
bool Acquire(const std::vector<Camera>& cameras, const std::vector<std::vector<PersonKeypoints>>& people,
             const TriangulationOptions& triangulation, const AssociationOptions& options,
             const PerformerTrack& track, std::vector<Eigen::Vector3d>* best_anchors) {
  const bool near_track = track.valid && track.anchors_in_world.size() == options.anchor_joints.size();
  const double min_conf = triangulation.min_confidence;
  std::vector<int> views;
  for (size_t c = 0; c < people.size() && c < cameras.size(); ++c) {
    bool any = false;
    for (const auto& p : people[c]) for (int j : options.anchor_joints) any = any || Usable(p, j, min_conf);
    if (any) views.push_back(static_cast<int>(c));
  }
  if (views.size() < 2) return false;
  if (static_cast<int>(views.size()) > options.max_hypothesis_views && options.max_hypothesis_views >= 2) {
    std::vector<int> spread;
    const int k = options.max_hypothesis_views;
    for (int i = 0; i < k; ++i) spread.push_back(views[static_cast<size_t>(i) * views.size() / static_cast<size_t>(k)]);
    views = spread;
  }
  // At first acquisition, hypotheses near the centre (the hint, else the volume's) beat the rest.
  bool has_centre = false;
  Eigen::Vector2d centre(0, 0);
  if (!near_track && options.performer_floor_hint) {
    has_centre = true;
    centre = *options.performer_floor_hint;
  } else if (!near_track) {
    const std::optional<Eigen::Vector3d> volume_centre = CaptureVolumeCentre(cameras);
    has_centre = volume_centre.has_value();
    if (has_centre) centre = volume_centre->head<2>();
  }
  const size_t na = options.anchor_joints.size();
  Best anywhere, central;
  std::vector<Eigen::Vector3d> anchors(na);
  std::vector<int> chosen;
  std::vector<RayObservation> pair(2);
  for (size_t va = 0; va < views.size(); ++va) {
    for (size_t vb = va + 1; vb < views.size(); ++vb) {
      const auto& ca = people[static_cast<size_t>(views[va])];
      const auto& cb = people[static_cast<size_t>(views[vb])];
      for (const auto& pa : ca) {
        for (const auto& pb : cb) {
          int solved = 0;
          for (size_t a = 0; a < na; ++a) {
            const int j = options.anchor_joints[a];
            anchors[a] = Eigen::Vector3d::Constant(std::nan(""));
            if (!Usable(pa, j, min_conf) || !Usable(pb, j, min_conf)) continue;
            pair[0] = MakeRay(cameras, views[va], pa[static_cast<size_t>(j)]);
            pair[1] = MakeRay(cameras, views[vb], pb[static_cast<size_t>(j)]);
            Eigen::Vector3d X;
            if (IntersectRays(pair, {}, triangulation.min_eigen_ratio, &X)) {
              anchors[a] = X;
              ++solved;
            }
          }
          if (!solved) continue;
          if (near_track && !(AnchorDistance(anchors, track.anchors_in_world) <= options.reacquire_radius_m)) continue;
          double err;
          const int support = MatchViews(cameras, people, anchors, options, min_conf, &chosen, &err);
          if (support < 2) continue;
          const double mean = err / support;
          anywhere.Offer(support, mean, anchors);
          if (has_centre && HorizontalDistance(anchors, centre) <= options.acquisition_radius_m) {
            central.Offer(support, mean, anchors);
          }
        }
      }
    }
  }
  const Best& best = central.have ? central : anywhere;
  if (best.have) *best_anchors = best.anchors;
  return best.have;
}

}  // namespace

std::optional<Eigen::Vector3d> CaptureVolumeCentre(const std::vector<Camera>& cameras) {
  std::vector<RayObservation> axes(cameras.size());
  for (size_t c = 0; c < cameras.size(); ++c) {
    axes[c].camera = static_cast<int>(c);
    axes[c].origin = cameras[c].CenterInWorld();
    axes[c].direction = cameras[c].cam_from_world_R.row(2).transpose().normalized();  // camera +Z in world
  }
  Eigen::Vector3d centre;
  if (!IntersectRays(axes, {}, TriangulationOptions().min_eigen_ratio, &centre)) return std::nullopt;
  return centre;
}

void UpdateTrackFromPose(const Pose& pose, const AssociationOptions& options, PerformerTrack* track) {
  std::vector<Eigen::Vector3d> anchors(options.anchor_joints.size(), Eigen::Vector3d::Constant(std::nan("")));
  bool any = false;
  for (size_t a = 0; a < anchors.size(); ++a) {
    const int j = options.anchor_joints[a];
    if (JointPresent(pose, j)) {
      anchors[a] = pose[j];
      any = true;
    }
  }
  if (any) {
    track->valid = true;
    track->anchors_in_world = anchors;
    track->frames_since_seen = 0;
  } else if (track->valid && ++track->frames_since_seen > options.max_track_gap) {
    track->valid = false;
  }
}

PerformerSelection SelectPerformer(const std::vector<Camera>& cameras,
                                   const std::vector<std::vector<PersonKeypoints>>& people,
                                   const TriangulationOptions& triangulation, const AssociationOptions& options,
                                   PerformerTrack* track) {
  PerformerSelection out;
  out.detections.resize(people.size());
  out.chosen.assign(people.size(), -1);
  const double min_conf = triangulation.min_confidence;
  std::vector<Eigen::Vector3d> anchors;
  std::vector<int> chosen;
  double err = 0;
  int matched = 0;
  // A track seen in the previous frame is projected; an older one (the performer was lost for a
  // while and has moved since) only bounds the acquisition (reacquire_radius_m): its projections
  // would match the few views that look along the performer's path, and a bystander lined up
  // with the old position in another view.
  if (track->valid && track->frames_since_seen == 0 && track->anchors_in_world.size() == options.anchor_joints.size()) {
    anchors = track->anchors_in_world;
    matched = MatchViews(cameras, people, anchors, options, min_conf, &chosen, &err);
  }
  if (matched < 2) {
    if (!Acquire(cameras, people, triangulation, options, *track, &anchors)) {
      if (track->valid && ++track->frames_since_seen > options.max_track_gap) track->valid = false;
      return out;
    }
    out.acquired = true;
    matched = MatchViews(cameras, people, anchors, options, min_conf, &chosen, &err);
  }
  // Refine from every matched view, then match once more against the refined anchors.
  RefineAndRematch(cameras, people, triangulation, options, &chosen, &anchors);
  int views = 0;
  for (size_t c = 0; c < chosen.size(); ++c) {
    if (chosen[c] < 0) continue;
    out.chosen[c] = chosen[c];
    out.detections[c] = people[c][static_cast<size_t>(chosen[c])];
    ++views;
  }
  out.found = views >= 2;
  if (out.found) {
    track->valid = true;
    track->anchors_in_world = anchors;
    track->frames_since_seen = 0;
  } else if (track->valid && ++track->frames_since_seen > options.max_track_gap) {
    track->valid = false;
  }
  return out;
}

namespace {

// Views a performer not tracked before must be matched in (SelectPeople's max_tracks).
constexpr int kMinNewPerformerViews = 3;

// The candidates of `people` not taken yet, and for each its index in `people`.
std::vector<std::vector<PersonKeypoints>> FreeCandidates(const std::vector<std::vector<PersonKeypoints>>& people,
                                                         const std::vector<std::vector<uint8_t>>& taken,
                                                         std::vector<std::vector<int>>* index) {
  std::vector<std::vector<PersonKeypoints>> free(people.size());
  index->assign(people.size(), {});
  for (size_t c = 0; c < people.size(); ++c)
    for (size_t p = 0; p < people[c].size(); ++p)
      if (!taken[c][p]) {
        free[c].push_back(people[c][p]);
        (*index)[c].push_back(static_cast<int>(p));
      }
  return free;
}

// A performer found with `anchors` (triangulated from the frame's candidates): the track and the
// velocity follow (the velocity only from consecutive frames).
void Seen(PeopleTrack* t, const std::vector<Eigen::Vector3d>& anchors) {
  const bool consecutive = t->track.valid && t->track.frames_since_seen == 0 &&
                           t->track.anchors_in_world.size() == anchors.size();
  t->velocity.assign(anchors.size(), Eigen::Vector3d::Constant(std::nan("")));
  if (consecutive)
    for (size_t a = 0; a < anchors.size(); ++a) t->velocity[a] = anchors[a] - t->track.anchors_in_world[a];
  t->track.valid = true;
  t->track.anchors_in_world = anchors;
  t->track.frames_since_seen = 0;
}

void Missed(PeopleTrack* t, const AssociationOptions& options) {
  t->velocity.clear();
  if (t->track.valid && ++t->track.frames_since_seen > options.max_track_gap) t->track.valid = false;
}

}  // namespace

std::vector<PerformerSelection> SelectPeople(const std::vector<Camera>& cameras,
                                             const std::vector<std::vector<PersonKeypoints>>& people,
                                             const TriangulationOptions& triangulation,
                                             const AssociationOptions& options, std::vector<PeopleTrack>* tracks,
                                             int max_tracks) {
  const size_t nc = std::min(people.size(), cameras.size()), na = options.anchor_joints.size();
  size_t n = tracks->size();
  const double min_conf = triangulation.min_confidence;
  std::vector<PerformerSelection> out(n);
  std::vector<std::vector<int>> chosen(n, std::vector<int>(people.size(), -1));
  std::vector<std::vector<uint8_t>> taken(people.size());
  for (size_t c = 0; c < people.size(); ++c) taken[c].assign(people[c].size(), 0);
  // 1. The performers seen in the previous frame, at their predicted anchors; per view the nearest
  // (performer, candidate) pairs first.
  std::vector<std::vector<Eigen::Vector3d>> predicted(n);
  std::vector<uint8_t> live(n, 0);
  for (size_t k = 0; k < n; ++k) {
    const PeopleTrack& t = (*tracks)[k];
    if (!t.track.valid || t.track.frames_since_seen != 0 || t.track.anchors_in_world.size() != na) continue;
    live[k] = 1;
    predicted[k] = t.track.anchors_in_world;
    for (size_t a = 0; a < na && a < t.velocity.size(); ++a)
      if (t.velocity[a].allFinite()) predicted[k][a] += t.velocity[a];
  }
  struct Pair {
    double error;
    size_t k;
    int p;
  };
  std::vector<Pair> pairs;
  std::vector<int> matched(n, 0);
  for (size_t c = 0; c < nc; ++c) {
    pairs.clear();
    for (size_t k = 0; k < n; ++k) {
      if (!live[k]) continue;
      for (size_t p = 0; p < people[c].size(); ++p) {
        const double e = AnchorError(cameras[c], people[c][p], predicted[k], options, min_conf);
        if (e <= options.gate_px) pairs.push_back({e, k, static_cast<int>(p)});
      }
    }
    std::sort(pairs.begin(), pairs.end(), [](const Pair& x, const Pair& y) {
      return std::tie(x.error, x.k, x.p) < std::tie(y.error, y.k, y.p);
    });
    for (const Pair& q : pairs) {
      if (chosen[q.k][c] >= 0 || taken[c][static_cast<size_t>(q.p)]) continue;
      chosen[q.k][c] = q.p;
      taken[c][static_cast<size_t>(q.p)] = 1;
      ++matched[q.k];
    }
  }
  std::vector<std::vector<Eigen::Vector3d>> anchors(n);
  std::vector<uint8_t> found(n, 0);
  for (size_t k = 0; k < n; ++k) {
    if (!live[k]) continue;
    if (matched[k] < 2) {  // not enough views: give them back for the acquisition
      for (size_t c = 0; c < nc; ++c)
        if (chosen[k][c] >= 0) taken[c][static_cast<size_t>(chosen[k][c])] = 0;
      chosen[k].assign(people.size(), -1);
      continue;
    }
    std::vector<Eigen::Vector3d> refined(na);
    anchors[k] = (*tracks)[k].track.anchors_in_world;
    if (TriangulateAnchors(cameras, people, chosen[k], triangulation, options, &refined) > 0)
      for (size_t a = 0; a < na; ++a)
        if (refined[a].allFinite()) anchors[k][a] = refined[a];
    found[k] = 1;
  }
  // 2. The others, acquired in index order among the candidates left; then, up to max_tracks, new
  // performers seen by kMinNewPerformerViews views or more (a new track from 2 views could be two
  // people's detections that happen to agree).
  for (size_t k = 0; k < n || static_cast<int>(n) < max_tracks; ++k) {
    const bool new_track = k == n;
    if (new_track) {
      tracks->emplace_back();
      out.emplace_back();
      chosen.emplace_back(people.size(), -1);
      anchors.emplace_back();
      found.push_back(0);
      ++n;
    }
    if (found[k]) continue;
    std::vector<std::vector<int>> index;
    const std::vector<std::vector<PersonKeypoints>> free = FreeCandidates(people, taken, &index);
    std::vector<Eigen::Vector3d> a;
    std::vector<int> pick;
    double err = 0;
    const int need = new_track ? kMinNewPerformerViews : 2;
    if (!Acquire(cameras, free, triangulation, options, (*tracks)[k].track, &a) ||
        MatchViews(cameras, free, a, options, min_conf, &pick, &err) < need) {
      if (new_track) {  // nobody new: the candidates left are no one's
        tracks->pop_back();
        out.pop_back();
        chosen.pop_back();
        anchors.pop_back();
        found.pop_back();
        --n;
        break;
      }
      continue;
    }
    RefineAndRematch(cameras, free, triangulation, options, &pick, &a);
    for (size_t c = 0; c < pick.size(); ++c) {
      if (pick[c] < 0) continue;
      chosen[k][c] = index[c][static_cast<size_t>(pick[c])];
      taken[c][static_cast<size_t>(chosen[k][c])] = 1;
    }
    anchors[k] = a;
    found[k] = 1;
    out[k].acquired = true;
  }
  for (size_t k = 0; k < n; ++k) {
    PerformerSelection& sel = out[k];
    sel.detections.resize(people.size());
    sel.chosen.assign(people.size(), -1);
    int views = 0;
    if (found[k]) {
      for (size_t c = 0; c < people.size(); ++c) {
        if (chosen[k][c] < 0) continue;
        sel.chosen[c] = chosen[k][c];
        sel.detections[c] = people[c][static_cast<size_t>(chosen[k][c])];
        ++views;
      }
    }
    sel.found = views >= 2;
    if (sel.found) Seen(&(*tracks)[k], anchors[k]);
    else Missed(&(*tracks)[k], options);
  }
  return out;
}

}  // namespace sbmpd
