#include "core/triangulation/view_labelling.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <random>

#include "core/keypoints/keypoint_model.h"
#include "core/synthetic/synthetic.h"
#include "core/triangulation/triangulation.h"

namespace sbmpd {
namespace {

// A view as a detector that read the person mirrored gives it: every left joint labelled right.
PersonKeypoints Mirrored(const PersonKeypoints& p) {
  const auto& m = BuiltinBody25Mirror();
  PersonKeypoints out = p;
  for (size_t j = 0; j < p.size(); ++j) out[j] = p[static_cast<size_t>(m[j])];
  return out;
}

// `share` of the views that see the person (seeded choice per frame), mirrored.
std::vector<int> MirrorSome(std::vector<PersonKeypoints>* views, double share, std::mt19937* rng) {
  std::vector<int> seen;
  for (size_t c = 0; c < views->size(); ++c) {
    int n = 0;
    for (const auto& k : (*views)[c]) n += k.confidence > 0;
    if (n >= 10) seen.push_back(static_cast<int>(c));
  }
  std::shuffle(seen.begin(), seen.end(), *rng);
  seen.resize(std::max<size_t>(1, static_cast<size_t>(share * static_cast<double>(seen.size()))));
  std::sort(seen.begin(), seen.end());
  for (int c : seen) (*views)[static_cast<size_t>(c)] = Mirrored((*views)[static_cast<size_t>(c)]);
  return seen;
}

double MaxJointError(const Pose& a, const Pose& b) {
  double worst = 0;
  for (int j = 0; j < kNumJoints; ++j) worst = std::max(worst, (a[j] - b[j]).norm());
  return worst;
}

TEST(ViewLabelling, Body25MirrorIsAnInvolutionFromTheModelFile) {
  const auto& m = BuiltinBody25Mirror();
  const auto& names = Body25JointNames();
  auto idx = [&](const char* n) { return static_cast<int>(std::find(names.begin(), names.end(), n) - names.begin()); };
  EXPECT_EQ(m[static_cast<size_t>(idx("LShoulder"))], idx("RShoulder"));
  EXPECT_EQ(m[static_cast<size_t>(idx("RHeel"))], idx("LHeel"));
  EXPECT_EQ(m[static_cast<size_t>(idx("Nose"))], idx("Nose"));
  EXPECT_EQ(m[static_cast<size_t>(idx("MidHip"))], idx("MidHip"));
  int pairs = 0;
  for (int j = 0; j < kNumJoints; ++j) {
    EXPECT_EQ(m[static_cast<size_t>(m[static_cast<size_t>(j)])], j);
    pairs += m[static_cast<size_t>(j)] > j;
  }
  EXPECT_EQ(pairs, 11);
  // BODY_25B has no MidHip of its own: the mean of its hips is its own mirror image.
  const KeypointModel b = ParseKeypointModels(EmbeddedKeypointModelsJson(), "embedded").at("body25b");
  EXPECT_TRUE(b.has_mirror);
  EXPECT_EQ(b.body25_mirror, m);
}

TEST(ViewLabelling, RepairsMirroredViewsExactlyAt12And53Cameras) {
  for (int ncam : {12, 53}) {
    const auto cams = MakeStudioRig(true, ncam);
    const auto poses = MakeWalkingSkeleton(60, 0);
    std::mt19937 rng(11);
    for (double share : {0.1, 0.25, 0.4}) {
      int frames = 0, mirrored = 0;
      for (size_t f = 0; f < poses.size(); f += 3, ++frames) {
        const auto clean = ProjectPose(cams, poses[f], 2.0, 5, static_cast<int64_t>(f));
        auto views = clean;
        const std::vector<int> truth = MirrorSome(&views, share, &rng);
        mirrored += static_cast<int>(truth.size());
        const FrameTriangulation fixed = TriangulateFrame(cams, views, TriangulationOptions{});
        ASSERT_EQ(fixed.flipped_cameras, truth) << ncam << " cameras, " << share << " mirrored, frame " << f;
        EXPECT_TRUE(fixed.flipped_pairs.empty());
        // The repaired rays are the clean ones: the same skeleton, bit for bit.
        const FrameTriangulation reference = TriangulateFrame(cams, clean, TriangulationOptions{});
        EXPECT_TRUE(reference.flipped_cameras.empty());
        for (int j = 0; j < kNumJoints; ++j) EXPECT_EQ(fixed.pose[j], reference.pose[j]) << j;
      }
      EXPECT_GE(mirrored, frames);  // at least one mirrored view in every frame
    }
  }
}

TEST(ViewLabelling, WithoutItMirroredViewsBendTheSkeleton) {
  // The same capture with the labelling off and the greedy robust step alone (no consensus): 40%
  // mirrored views pull joints by decimetres, since the least squares of all rays is dragged
  // before the first view is dropped. The labelling repairs them.
  const auto cams = MakeStudioRig(true, 12);
  const auto poses = MakeWalkingSkeleton(30, 0);
  std::mt19937 rng(3);
  TriangulationOptions off;
  off.view_labelling = false;
  off.consensus = false;
  double worst = 0;
  for (size_t f = 0; f < poses.size(); f += 3) {
    auto views = ProjectPose(cams, poses[f], 2.0, 5, static_cast<int64_t>(f));
    MirrorSome(&views, 0.4, &rng);
    const FrameTriangulation plain = TriangulateFrame(cams, views, off);
    EXPECT_TRUE(plain.flipped_cameras.empty());
    worst = std::max(worst, MaxJointError(plain.pose, poses[f]));
    EXPECT_LT(MaxJointError(TriangulateFrame(cams, views, TriangulationOptions{}).pose, poses[f]), 0.02) << f;
  }
  EXPECT_GT(worst, 0.1);
}

TEST(ViewLabelling, LegsSwappedInSomeViewsAreRepairedPairByPair) {
  // A detector that swaps only the legs of three views (knees, ankles, feet; the hips, arms and
  // face as they are). Whichever way the whole-view pass reads such a view (the five leg pairs,
  // far apart, may outweigh the rest), the pair pass leaves every leg pair it can judge with its true labels,
  // and the skeleton is the clean one within 1 cm. (A pair that a view sees closer than C = 40 px,
  // such as the hips or the knees from the side, can keep the whole view's label: too little
  // evidence to move it.) Without the pair pass some leg pair keeps a wrong label.
  const auto& names = Body25JointNames();
  const auto& m = BuiltinBody25Mirror();
  std::vector<int> legs;
  for (const char* n : {"LKnee", "LAnkle", "LBigToe", "LSmallToe", "LHeel"}) {
    legs.push_back(static_cast<int>(std::find(names.begin(), names.end(), n) - names.begin()));
  }
  bool some_wrong_without = false;
  for (int ncam : {12, 53}) {
    const auto cams = MakeStudioRig(true, ncam);
    const auto poses = MakeWalkingSkeleton(30, 0);
    for (size_t f = 0; f < poses.size(); f += 5) {
      const auto clean = ProjectPose(cams, poses[f], 2.0, 5, static_cast<int64_t>(f));
      auto views = clean;
      const std::vector<int> swapped = {1, 4, 7};
      for (int c : swapped) {
        for (int l : legs) std::swap(views[static_cast<size_t>(c)][static_cast<size_t>(l)], views[static_cast<size_t>(c)][static_cast<size_t>(m[static_cast<size_t>(l)])]);
      }
      const FrameTriangulation fixed = TriangulateFrame(cams, views, TriangulationOptions{});
      // The labels used in the end, per (view, leg pair): the whole view's flip, then the pair's.
      const auto labels_right = [&](const FrameTriangulation& t) {
        bool all = true;
        for (size_t c = 0; c < cams.size(); ++c) {
          const bool view = std::count(t.flipped_cameras.begin(), t.flipped_cameras.end(), static_cast<int>(c)) > 0;
          const bool truth = std::count(swapped.begin(), swapped.end(), static_cast<int>(c)) > 0;
          for (int l : legs) {
            const std::pair<int, int> key(static_cast<int>(c), std::min(l, m[static_cast<size_t>(l)]));
            const bool pair = std::count(t.flipped_pairs.begin(), t.flipped_pairs.end(), key) > 0;
            // A pair the view sees closer than C (40 px) cannot outweigh the prior: not judged.
            const auto& a = clean[c][static_cast<size_t>(l)];
            const auto& b = clean[c][static_cast<size_t>(m[static_cast<size_t>(l)])];
            if (a.confidence <= 0 || b.confidence <= 0 || (a.pixel - b.pixel).norm() < 40.0) continue;
            all = all && (view != pair) == truth;
          }
        }
        return all;
      };
      EXPECT_TRUE(labels_right(fixed)) << ncam << " cameras, frame " << f;
      EXPECT_LT(MaxJointError(fixed.pose, TriangulateFrame(cams, clean, TriangulationOptions{}).pose), 0.01) << f;
      TriangulationOptions views_only;
      views_only.pair_labelling = false;
      some_wrong_without = some_wrong_without || !labels_right(TriangulateFrame(cams, views, views_only));
    }
  }
  EXPECT_TRUE(some_wrong_without);
}

TEST(ViewLabelling, CleanViewsAreNeverFlipped) {
  for (int ncam : {4, 12, 53}) {
    const auto cams = MakeStudioRig(true, ncam);
    const auto poses = MakeWalkingSkeleton(240, 20);
    for (size_t f = 0; f < poses.size(); ++f) {
      const auto views = ProjectPose(cams, poses[f], 4.5, 9, static_cast<int64_t>(f));
      const FrameTriangulation t = TriangulateFrame(cams, views, TriangulationOptions{});
      ASSERT_TRUE(t.flipped_cameras.empty() && t.flipped_pairs.empty()) << ncam << " cameras, frame " << f;
    }
  }
}

TEST(ViewLabelling, ModelFileErrorsNameTheProblem) {
  auto doc = [](const std::string& mirror) {
    return std::string(R"({"models": {"m": {"keypoints": ["LHip", "RHip", "Nose"],
      "to_body25": {"LHip": ["LHip"], "RHip": ["RHip"], "Nose": ["Nose"]}, "mirror": )") + mirror + "}}}";
  };
  EXPECT_EQ(ParseKeypointModels(doc(R"([["LHip", "RHip"]])"), "f.json").at("m").body25_mirror[12], 9);
  for (const auto& [bad, says] : std::vector<std::pair<std::string, std::string>>{
           {R"([["LHip", "Knee"]])", "is not one of the model's keypoints"},
           {R"([["LHip", "RHip"], ["RHip", "Nose"]])", "is paired twice"},
           {R"([["LHip", "LHip"]])", "is paired twice"},
           {R"([["LHip"]])", "is not a [left, right] pair"},
           {R"("LHip")", "must be a list"}}) {
    try {
      ParseKeypointModels(doc(bad), "f.json");
      ADD_FAILURE() << bad;
    } catch (const std::exception& e) {
      EXPECT_NE(std::string(e.what()).find("f.json"), std::string::npos) << e.what();
      EXPECT_NE(std::string(e.what()).find(says), std::string::npos) << e.what();
    }
  }
  // A mirrored keypoint that no BODY_25 joint is made of.
  const std::string one_sided = R"({"models": {"m": {"keypoints": ["LHip", "RHip"],
      "to_body25": {"LHip": ["LHip"]}, "mirror": [["LHip", "RHip"]]}}})";
  EXPECT_THROW(ParseKeypointModels(one_sided, "f.json"), std::exception);
}

}  // namespace
}  // namespace sbmpd
