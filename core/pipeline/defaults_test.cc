// Every default lives once, in sbmpd.toml (core/config/study_config.h). The algorithm folders do
// not read the config, so their option structs carry the same values as literals: this test fails
// when one of them differs from what the pipeline resolves from the built-in config.
#include <gtest/gtest.h>

#include "core/config/study_config.h"
#include "core/evaluation/protocols.h"
#include "core/matching/composition.h"
#include "core/matching/match_points.h"
#include "core/pipeline/options.h"
#include "core/similarity/alignment.h"
#include "core/similarity/distance_matrix.h"
#include "core/triangulation/person_association.h"
#include "core/triangulation/triangulation.h"

namespace sbmpd {
namespace {

void ExpectSameWeights(const JointWeights& got, const JointWeights& want, const char* what) {
  EXPECT_EQ(got.name(), want.name()) << what;
  EXPECT_EQ(got.uniform(), want.uniform()) << what;
  for (int j = 0; j < kNumJoints; ++j) {
    EXPECT_DOUBLE_EQ(got.weight(j), want.weight(j)) << what << " joint " << j;
    EXPECT_EQ(got.relative(j), want.relative(j)) << what << " joint " << j;  // what the kernels multiply by
  }
}

TEST(Defaults, TriangulationOptionsAreTheConfigs) {
  const TriangulationOptions want = ToTriangulationOptions(DefaultStudyConfig().triangulation), got;
  EXPECT_EQ(got.min_confidence, want.min_confidence);
  EXPECT_EQ(got.min_views, want.min_views);
  EXPECT_EQ(got.max_reprojection_px, want.max_reprojection_px);
  EXPECT_EQ(got.weight_by_confidence, want.weight_by_confidence);
  EXPECT_EQ(got.view_labelling, want.view_labelling);
  EXPECT_EQ(got.consensus, want.consensus);
}

TEST(Defaults, AssociationOptionsAreTheConfigs) {
  const AssociationOptions want = ToAssociationOptions(DefaultStudyConfig().triangulation), got;
  EXPECT_EQ(got.gate_px, want.gate_px);
  EXPECT_EQ(got.acquisition_radius_m, want.acquisition_radius_m);
}

TEST(Defaults, DistanceAndCutSearchOptionsAreTheConfigs) {
  const StudyConfig& c = DefaultStudyConfig();
  const DistanceOptions want = ToDistanceOptions(c.similarity), got;
  EXPECT_EQ(got.align, want.align);
  EXPECT_EQ(got.min_common_joints, want.min_common_joints);
  EXPECT_EQ(kMinCommonJoints, c.similarity.min_common_joints);
  ExpectSameWeights(got.weights, want.weights, "similarity.joint_weights");

  const CutSearchOptions want_cuts = ToCutSearchOptions(c), got_cuts;
  EXPECT_EQ(got_cuts.window_m, want_cuts.window_m);
  EXPECT_EQ(got_cuts.threshold, want_cuts.threshold);
  EXPECT_EQ(got_cuts.max_mean_joint_distance_m, want_cuts.max_mean_joint_distance_m);
  ExpectSameWeights(got_cuts.distance.weights, want_cuts.distance.weights, "cut search distance");
  ExpectSameWeights(got_cuts.gate_weights, want_cuts.gate_weights, "matching.gate_joint_weights");
}

TEST(Defaults, MatchingOptionsAreTheConfigs) {
  const StudyConfig& c = DefaultStudyConfig();
  const LocalMinimaOptions minima;
  EXPECT_EQ(minima.window_m, c.similarity.window_m);
  EXPECT_EQ(minima.below, c.matching.threshold);
  const MatchPointOptions points;
  EXPECT_EQ(points.window_m, c.similarity.window_m);
  EXPECT_EQ(points.threshold, c.matching.threshold);
  EXPECT_EQ(ComposeOptions{}.blend_margin_frames, c.matching.blend_margin);
}

TEST(Defaults, ProtocolOptionsAreTheConfigs) {
  const StudyConfig& c = DefaultStudyConfig();
  const ProtocolOptions want = ToProtocolOptions(c, false), got;
  EXPECT_EQ(got.threshold, want.threshold);
  EXPECT_EQ(got.strict_m, want.strict_m);
  EXPECT_EQ(got.truth_is_metres, want.truth_is_metres);
  EXPECT_EQ(got.exclude_band, want.exclude_band);
  EXPECT_EQ(want.exclude_band, TrivialBand(c.similarity.window_m));
}

}  // namespace
}  // namespace sbmpd
