// Bystanders: the performer is found across views and followed; bystanders never pull the skeleton.
#include "core/triangulation/person_association.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <functional>
#include <limits>

#include "core/synthetic/synthetic.h"
#include "core/triangulation/sequence.h"

namespace sbmpd {
namespace {

Pose Shifted(const Pose& p, const Eigen::Vector3d& by) {
  Pose q = p;
  for (int j = 0; j < kNumJoints; ++j) q[j] += by;
  return q;
}

double MaxJointError(const Pose& a, const Pose& truth) {
  double worst = 0;
  for (int j = 0; j < kNumJoints; ++j) {
    if (JointPresent(a, j)) worst = std::max(worst, (a[j] - truth[j]).norm());
  }
  return worst;
}

struct Crowd {
  std::vector<Camera> cams = MakeStudioRig(false, 16);
  std::vector<Pose> performer = MakeWalkingSkeleton(40);
  std::vector<Pose> bystander;
  Crowd() {
    for (const auto& p : performer) bystander.push_back(Shifted(p, Eigen::Vector3d(1.5, 0.3, 0)));
  }
};

// Bystander listed first and more confident (0.99 vs 0.9) in 12 of the 16 views (a majority, so
// the single-person rule follows it); in some frames two
// views see only the bystander.
std::vector<std::vector<PersonKeypoints>> CrowdFrame(const Crowd& s, size_t f) {
  const auto perf = ProjectPose(s.cams, s.performer[f], 1.0, 7, static_cast<int64_t>(f));
  auto by = ProjectPose(s.cams, s.bystander[f], 1.0, 8, static_cast<int64_t>(f));
  std::vector<std::vector<PersonKeypoints>> people(s.cams.size());
  for (size_t c = 0; c < s.cams.size(); ++c) {
    if (c % 4 != 3) {
      for (auto& k : by[c]) if (k.confidence > 0) k.confidence = 0.99;
      people[c].push_back(by[c]);
    }
    const bool performer_hidden = f % 10 == 3 && (c == 0 || c == 2);
    if (!performer_hidden) people[c].push_back(perf[c]);
  }
  return people;
}

TEST(PersonAssociation, BystandersNeverPullTheSkeleton) {
  const Crowd s;
  const size_t n = s.performer.size();
  std::vector<long long> frames(n);
  for (size_t f = 0; f < n; ++f) frames[f] = static_cast<long long>(f);
  const TriangulationOptions tri;
  const SequenceTriangulation r = TriangulatePeopleSequence(
      s.cams, frames, [&](size_t f) { return CrowdFrame(s, f); }, tri, AssociationOptions());
  EXPECT_EQ(r.summary.frames_multi_person, static_cast<long long>(n));
  EXPECT_EQ(r.summary.frames_performer_lost, 0);
  double worst = 0;
  for (size_t f = 0; f < n; ++f) {
    worst = std::max(worst, MaxJointError(r.skeleton.poses[f], s.performer[f]));
    EXPECT_GE(std::count_if(r.skeleton.poses[f].begin(), r.skeleton.poses[f].end(),
                            [](const Eigen::Vector3d& p) { return std::isfinite(p.x()); }),
              20) << f;
  }
  EXPECT_LT(worst, 0.01);  // 1 px noise on 8-16 views: millimetres
  // The camera 0 diagnostics: it saw people every frame, the performer in all but the hidden frames.
  EXPECT_EQ(r.summary.cameras[0].frames_with_people, static_cast<long long>(n));
  EXPECT_EQ(r.summary.cameras[0].frames_detected, static_cast<long long>(n) - 4);

  // Control: the single-person rule (most confident per view) follows the bystander in half the
  // views, and the skeleton is pulled far off.
  const SequenceTriangulation naive = TriangulateSequence(
      s.cams, frames,
      [&](size_t f) {
        auto people = CrowdFrame(s, f);
        std::vector<PersonKeypoints> det(people.size());
        for (size_t c = 0; c < people.size(); ++c) {
          const int best = MostConfidentPerson(people[c]);
          if (best >= 0) det[c] = people[c][static_cast<size_t>(best)];
        }
        return det;
      },
      tri);
  double naive_worst = 0;
  for (size_t f = 0; f < n; ++f) naive_worst = std::max(naive_worst, MaxJointError(naive.skeleton.poses[f], s.performer[f]));
  EXPECT_GT(naive_worst, 0.3);
}

TEST(PersonAssociation, TrackFollowsOnePersonWhenBothAreEverywhere) {
  const Crowd s;
  const size_t n = s.performer.size();
  PerformerTrack track;
  const TriangulationOptions tri;
  int followed = -1;  // 0 = performer, 1 = bystander
  for (size_t f = 0; f < n; ++f) {
    const auto a = ProjectPose(s.cams, s.performer[f], 1.0, 1, static_cast<int64_t>(f));
    const auto b = ProjectPose(s.cams, s.bystander[f], 1.0, 2, static_cast<int64_t>(f));
    std::vector<std::vector<PersonKeypoints>> people(s.cams.size());
    for (size_t c = 0; c < s.cams.size(); ++c) {
      if ((f + c) % 2) people[c] = {a[c], b[c]};  // the order changes from frame to frame and view to view
      else people[c] = {b[c], a[c]};
    }
    const PerformerSelection sel = SelectPerformer(s.cams, people, tri, AssociationOptions(), &track);
    ASSERT_TRUE(sel.found) << f;
    EXPECT_EQ(sel.acquired, f == 0) << f;
    const Pose pose = TriangulateFrame(s.cams, sel.detections, tri).pose;
    const int who = MaxJointError(pose, s.performer[f]) < 0.02 ? 0 : (MaxJointError(pose, s.bystander[f]) < 0.02 ? 1 : 2);
    ASSERT_NE(who, 2) << "frame " << f << ": a mixture";
    if (f == 0) followed = who;
    EXPECT_EQ(who, followed) << "frame " << f << ": switched person";
  }
  EXPECT_EQ(followed, 0);  // the one near the volume's centre
}

TEST(PersonAssociation, ABystanderLeftAloneIsNotTakenForThePerformer) {
  const Crowd s;
  PerformerTrack track;
  const TriangulationOptions tri;
  for (size_t f = 0; f < 20; ++f) {
    const bool performer_gone = f >= 8 && f < 13;  // leaves every view for 5 frames
    const auto a = ProjectPose(s.cams, s.performer[f], 1.0, 1, static_cast<int64_t>(f));
    const auto b = ProjectPose(s.cams, s.bystander[f], 1.0, 2, static_cast<int64_t>(f));
    std::vector<std::vector<PersonKeypoints>> people(s.cams.size());
    for (size_t c = 0; c < s.cams.size(); ++c) {
      people[c].push_back(b[c]);
      if (!performer_gone) people[c].push_back(a[c]);
    }
    const PerformerSelection sel = SelectPerformer(s.cams, people, tri, AssociationOptions(), &track);
    if (performer_gone) {
      EXPECT_FALSE(sel.found) << f;
      continue;
    }
    ASSERT_TRUE(sel.found) << f;
    const Pose pose = TriangulateFrame(s.cams, sel.detections, tri).pose;
    // Frame 0: both are seen everywhere; the performer stands near the volume's centre, the
    // bystander (2.3 m out) does not, so the acquisition starts on the performer.
    if (f == 0) ASSERT_LT(MaxJointError(pose, s.performer[f]), 0.02) << "acquired the bystander first";
    EXPECT_LT(MaxJointError(pose, s.performer[f]), 0.02) << f;
  }
  AssociationOptions forgetful;
  forgetful.max_track_gap = 2;  // the track is dropped while the performer is away...
  PerformerTrack t2;
  int bystander_frames = 0;
  for (size_t f = 0; f < 13; ++f) {
    const auto a = ProjectPose(s.cams, s.performer[f], 1.0, 1, static_cast<int64_t>(f));
    const auto b = ProjectPose(s.cams, s.bystander[f], 1.0, 2, static_cast<int64_t>(f));
    std::vector<std::vector<PersonKeypoints>> people(s.cams.size());
    for (size_t c = 0; c < s.cams.size(); ++c) people[c] = f < 8 ? std::vector<PersonKeypoints>{a[c], b[c]} : std::vector<PersonKeypoints>{b[c]};
    const PerformerSelection sel = SelectPerformer(s.cams, people, tri, forgetful, &t2);
    if (sel.found && f >= 8 && MaxJointError(TriangulateFrame(s.cams, sel.detections, tri).pose, s.bystander[f]) < 0.02) ++bystander_frames;
  }
  EXPECT_GT(bystander_frames, 0);  // ...then the one person left is acquired: the radius is what protects
}

// One frame: the bystander (listed first) in every view, the performer in the views of
// `performer_views` only.
std::vector<std::vector<PersonKeypoints>> BystanderEverywhere(const std::vector<Camera>& cams, const Pose& performer,
                                                              const Pose& bystander, size_t performer_views) {
  const auto a = ProjectPose(cams, performer, 1.0, 1, 0);
  const auto b = ProjectPose(cams, bystander, 1.0, 2, 0);
  std::vector<std::vector<PersonKeypoints>> people(cams.size());
  for (size_t c = 0; c < cams.size(); ++c) {
    people[c].push_back(b[c]);
    if (c < performer_views) people[c].push_back(a[c]);
  }
  return people;
}

// How many views hold one anchor (Neck or MidHip) of the person at least.
size_t ViewsWithAnAnchor(const std::vector<PersonKeypoints>& views) {
  return static_cast<size_t>(std::count_if(views.begin(), views.end(), [](const PersonKeypoints& p) {
    return p[1].confidence > 0 || p[8].confidence > 0;
  }));
}

// Whom a fresh acquisition picks: 0 the performer, 1 the bystander, 2 nobody or a mixture.
int FirstAcquisition(const std::vector<Camera>& cams, const std::vector<std::vector<PersonKeypoints>>& people,
                     const Pose& performer, const Pose& bystander, const AssociationOptions& options) {
  PerformerTrack track;
  const TriangulationOptions tri;
  const PerformerSelection sel = SelectPerformer(cams, people, tri, options, &track);
  if (!sel.found || !sel.acquired) return 2;
  const Pose pose = TriangulateFrame(cams, sel.detections, tri).pose;
  if (MaxJointError(pose, performer) < 0.02) return 0;
  return MaxJointError(pose, bystander) < 0.02 ? 1 : 2;
}

TEST(PersonAssociation, VolumeCentreIsWhereTheCamerasLook) {
  const auto centre = CaptureVolumeCentre(MakeStudioRig());
  ASSERT_TRUE(centre.has_value());
  EXPECT_LT(centre->head<2>().norm(), 1e-9);  // on the volume's axis (the rig is symmetric about it)
  EXPECT_GT(centre->z(), 0.5);                // between the overhead aim points and the towers'
  EXPECT_LT(centre->z(), 1.2);
  std::vector<Camera> pair = MakeStudioRig(false, 2);
  pair[1] = pair[0];
  pair[1].cam_from_world_t.x() += 0.5;  // same orientation: parallel axes, no common point
  EXPECT_FALSE(CaptureVolumeCentre(pair).has_value());
}

TEST(PersonAssociation, ABystanderSeenByMoreViewsOutsideTheCentreIsNotAcquired) {
  const Crowd s;
  const Pose& performer = s.performer[0];  // 0.8 m from the volume's axis
  const Pose& bystander = s.bystander[0];  // 2.3 m from it: outside the 1.4 m disc
  // The performer in 3 views fewer than see the bystander (some cameras cannot see that far out).
  const size_t bystander_views = ViewsWithAnAnchor(ProjectPose(s.cams, bystander, 0, 2, 0));
  ASSERT_GE(bystander_views, 7u);
  const auto people = BystanderEverywhere(s.cams, performer, bystander, bystander_views - 3);
  EXPECT_EQ(FirstAcquisition(s.cams, people, performer, bystander, AssociationOptions()), 0);
  // Control: with every position counting as central, the most views win: the bystander.
  AssociationOptions anywhere;
  anywhere.acquisition_radius_m = std::numeric_limits<double>::infinity();
  EXPECT_EQ(FirstAcquisition(s.cams, people, performer, bystander, anywhere), 1);
}

TEST(PersonAssociation, TheUserCanNameThePerformer) {
  const Crowd s;
  const Pose& performer = s.performer[0];                             // at (0.8, 0)
  const Pose bystander = Shifted(performer, Eigen::Vector3d(-1.7, 0.2, 0));  // at (-0.9, 0.2): central too
  const auto people = BystanderEverywhere(s.cams, performer, bystander, 10);
  // Both stand near the centre: the one seen by more views is taken...
  EXPECT_EQ(FirstAcquisition(s.cams, people, performer, bystander, AssociationOptions()), 1);
  // ...unless the user says where the performer stands.
  AssociationOptions named;
  named.performer_floor_hint = Eigen::Vector2d(0.8, 0.0);
  EXPECT_EQ(FirstAcquisition(s.cams, people, performer, bystander, named), 0);
  named.performer_floor_hint = Eigen::Vector2d(-0.9, 0.2);
  EXPECT_EQ(FirstAcquisition(s.cams, people, performer, bystander, named), 1);
}

TEST(PersonAssociation, NobodyAgreesIsNotFound) {
  const Crowd s;
  PerformerTrack track;
  // Two views 90 degrees apart (cam_01, cam_14), each with a different person: their rays meet
  // nowhere near both. (Rays of two different people can meet by chance, a 2-view ghost that
  // support 2 cannot tell from a person seen twice: for this frame, 49 of the 240 ordered view
  // pairs of the 16-camera rig, among them cam_01 with the opposite cam_28.)
  std::vector<std::vector<PersonKeypoints>> people(s.cams.size());
  people[0] = {ProjectPose(s.cams, s.performer[0], 0, 1, 0)[0]};
  people[4] = {ProjectPose(s.cams, s.bystander[0], 0, 1, 0)[4]};
  const PerformerSelection sel = SelectPerformer(s.cams, people, TriangulationOptions(), AssociationOptions(), &track);
  EXPECT_FALSE(sel.found);
  EXPECT_FALSE(track.valid);
}

// Issue 26: several performers. Their true poses (MakeCrowd: circles walked in alternate
// directions, passing 0.45 m apart, hip to hip), projected with pixel noise, listed per view in an
// order that changes every frame; `hidden(k, f)` takes performer k out of every view in frame f.
struct People {
  std::vector<Camera> cams;
  std::vector<std::vector<Pose>> truth;
  People(int n, int cameras, int frames) : cams(MakeStudioRig(false, cameras)), truth(MakeCrowd(n, frames, 0, 0.3)) {}
  template <typename Hidden>
  std::vector<std::vector<PersonKeypoints>> Frame(size_t f, Hidden hidden) const {
    std::vector<std::vector<PersonKeypoints>> people(cams.size());
    for (size_t k = 0; k < truth.size(); ++k) {
      if (hidden(k, f)) continue;
      const auto views = ProjectPose(cams, truth[k][f], 4.0, 11 + k, static_cast<int64_t>(f));
      for (size_t c = 0; c < cams.size(); ++c) people[c].push_back(views[c]);
    }
    for (size_t c = 0; c < cams.size(); ++c)
      if ((f + c) % 2) std::reverse(people[c].begin(), people[c].end());
    return people;
  }
};

// Mean distance of a triangulated pose's joints to a true pose's.
double MeanJointError(const Pose& a, const Pose& truth) {
  double sum = 0;
  int n = 0;
  for (int j = 0; j < kNumJoints; ++j)
    if (JointPresent(a, j)) sum += (a[j] - truth[j]).norm(), ++n;
  return n ? sum / n : std::numeric_limits<double>::infinity();
}

// Each output follows one performer for the whole take: in every frame it was found its pose is
// nearest that performer's truth (no id switch), within `max_error_m` of it. Returns the ids'
// truths.
std::vector<size_t> ExpectFollowed(const People& s, const PeopleSequenceTriangulation& r, double max_error_m) {
  std::vector<size_t> owner;
  for (size_t k = 0; k < r.people.size(); ++k) {
    const auto& poses = r.people[k].skeleton.poses;
    std::vector<size_t> nearest;
    for (size_t f = 0; f < poses.size(); ++f) {
      size_t best = 0;
      for (size_t t = 1; t < s.truth.size(); ++t)
        if (MeanJointError(poses[f], s.truth[t][f]) < MeanJointError(poses[f], s.truth[best][f])) best = t;
      nearest.push_back(best);
    }
    size_t first = 0;  // the first frame it was found in
    while (first + 1 < poses.size() && !std::isfinite(MeanJointError(poses[first], s.truth[0][first]))) ++first;
    owner.push_back(nearest[first]);
    for (size_t f = 0; f < poses.size(); ++f) {
      if (!std::isfinite(MeanJointError(poses[f], s.truth[0][f]))) continue;  // not found in this frame
      EXPECT_EQ(nearest[f], owner.back()) << "output " << k << " switched to performer " << nearest[f] << " at frame " << f;
      EXPECT_LT(MeanJointError(poses[f], s.truth[owner.back()][f]), max_error_m) << "output " << k << " frame " << f;
    }
  }
  std::vector<size_t> sorted = owner;
  std::sort(sorted.begin(), sorted.end());
  EXPECT_TRUE(std::adjacent_find(sorted.begin(), sorted.end()) == sorted.end()) << "two outputs follow one performer";
  return owner;
}

PeopleSequenceTriangulation RunPeople(const People& s, int people, const std::function<bool(size_t, size_t)>& hidden) {
  const size_t n = s.truth[0].size();
  std::vector<long long> frames(n);
  for (size_t f = 0; f < n; ++f) frames[f] = static_cast<long long>(f);
  return TriangulatePeopleSequences(s.cams, frames, [&](size_t f) { return s.Frame(f, hidden); },
                                    TriangulationOptions(), AssociationOptions(), people);
}

TEST(SeveralPeople, EachIsFollowedThroughCrossingsWithNoSwitch) {
  // 240 frames (8 s): every pair of neighbours passes 0.45 m apart, facing opposite ways.
  for (int cameras : {53, 12}) {
    for (int n : {2, 3}) {
      const People s(n, cameras, 240);
      const PeopleSequenceTriangulation r = RunPeople(s, n, [](size_t, size_t) { return false; });
      ASSERT_EQ(r.people.size(), static_cast<size_t>(n));
      ExpectFollowed(s, r, 0.03);
      for (int k = 0; k < n; ++k) {
        EXPECT_EQ(std::count(r.found[k].begin(), r.found[k].end(), 1), 240) << k;
        EXPECT_EQ(std::count(r.acquired[k].begin(), r.acquired[k].end(), 1), 1) << k;  // once, at first sight
        EXPECT_TRUE(r.acquired[k][0]) << k;
      }
    }
  }
}

TEST(SeveralPeople, AShortOcclusionKeepsTheId) {
  // Performer 2 is out of every view for 6 frames while passing performer 1 (they are nearest at
  // frame 27, 0.45 m apart): lost, then acquired
  // again near where it was last seen, under its own id.
  const People s(2, 16, 120);
  const PeopleSequenceTriangulation r = RunPeople(s, 2, [](size_t k, size_t f) { return k == 1 && f >= 24 && f < 30; });
  const std::vector<size_t> owner = ExpectFollowed(s, r, 0.03);
  const size_t second = owner[0] == 1 ? 0 : 1;  // the output following performer 2
  for (size_t f = 24; f < 30; ++f) EXPECT_FALSE(r.found[second][f]) << f;
  EXPECT_TRUE(r.acquired[second][30]);
  EXPECT_EQ(std::count(r.found[1 - second].begin(), r.found[1 - second].end(), 1), 120);
}

TEST(SeveralPeople, MorePeopleAskedForThanSeen) {
  // Two performers in the views, three asked for: the third is never found (the caller's error).
  const People s(2, 16, 30);
  const PeopleSequenceTriangulation r = RunPeople(s, 3, [](size_t, size_t) { return false; });
  ASSERT_EQ(r.found.size(), 3u);
  EXPECT_EQ(std::count(r.found[2].begin(), r.found[2].end(), 1), 0);
  ExpectFollowed(s, PeopleSequenceTriangulation{{r.people[0], r.people[1]}, {r.found[0], r.found[1]}, {}}, 0.03);
}

TEST(SeveralPeople, AutoFollowsEveryoneInTheOrderOfFirstSight) {
  // --people auto: 3 performers, the third entering at frame 30 (out of every view before): three
  // performers, the third acquired at frame 30 and followed from there, none switching.
  const People s(3, 16, 120);
  const PeopleSequenceTriangulation r = RunPeople(s, kPeopleAuto, [](size_t k, size_t f) { return k == 2 && f < 30; });
  ASSERT_EQ(r.people.size(), 3u);
  const std::vector<size_t> owner = ExpectFollowed(s, r, 0.03);
  EXPECT_EQ(owner[2], 2u);  // the late one is the third id
  for (size_t f = 0; f < 30; ++f) EXPECT_FALSE(r.found[2][f]) << f;
  EXPECT_TRUE(r.acquired[2][30]);
  EXPECT_EQ(std::count(r.found[2].begin(), r.found[2].end(), 1), 90);
  // Nobody else is made up from the detections: 2 performers give 2.
  const People two(2, 16, 60);
  EXPECT_EQ(RunPeople(two, kPeopleAuto, [](size_t, size_t) { return false; }).people.size(), 2u);
}

}  // namespace
}  // namespace sbmpd
