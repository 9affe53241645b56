#include "core/pipeline/options.h"

#include <algorithm>
#include <cmath>

#include "core/similarity/joint_weights.h"

namespace sbmpd {

TriangulationOptions ToTriangulationOptions(const TriangulationConfig& c) {
  TriangulationOptions o;
  o.min_confidence = c.min_confidence;
  o.min_views = c.min_views;
  o.max_reprojection_px = c.max_reprojection_px;
  o.weight_by_confidence = c.weight_by_confidence;
  o.view_labelling = c.view_labelling;
  o.consensus = c.consensus;
  return o;
}

AssociationOptions ToAssociationOptions(const TriangulationConfig& c) {
  AssociationOptions o;
  o.gate_px = c.association_px;
  o.acquisition_radius_m = c.acquisition_radius_m;
  return o;
}

DistanceOptions ToDistanceOptions(const SimilarityConfig& c) {
  DistanceOptions o;
  o.align = c.align;
  o.min_common_joints = c.min_common_joints;
  o.weights = ResolveJointWeights(c.joint_weights);
  return o;
}

CutSearchOptions ToCutSearchOptions(const StudyConfig& c) { return ToCutSearchOptions(c, ToDistanceOptions(c.similarity)); }

CutSearchOptions ToCutSearchOptions(const StudyConfig& c, const DistanceOptions& distance) {
  CutSearchOptions o;
  o.window_m = c.similarity.window_m;
  o.threshold = c.matching.threshold;
  o.max_mean_joint_distance_m = c.matching.max_mean_joint_m;
  o.distance = distance;
  o.gate_weights = ResolveJointWeights(c.matching.gate_joint_weights);
  return o;
}

ProtocolOptions ToProtocolOptions(const StudyConfig& c, bool strict, int64_t exclude_band) {
  ProtocolOptions o;
  o.threshold = c.evaluation.tgt_threshold;
  o.truth_is_metres = strict;
  o.strict_m = c.evaluation.strict_m;
  o.exclude_band = exclude_band >= 0 ? exclude_band : TrivialBand(c.similarity.window_m);
  return o;
}

LoopOptions ToLoopOptions(const MatchingConfig& c, double fps, int top) {
  return LoopOptionsFromSeconds(c.loop_min_s, c.loop_max_s <= 0 ? -1.0 : c.loop_max_s, fps, top);
}

}  // namespace sbmpd
