// The library's option structs filled from the study config (core/config/study_config.h), so
// every command, the clip-set search and the bindings turn the same parameters into the same
// options.
#pragma once

#include <cstdint>

#include "core/config/study_config.h"
#include "core/evaluation/protocols.h"
#include "core/triangulation/person_association.h"
#include "core/matching/loops.h"
#include "core/matching/match_points.h"
#include "core/similarity/distance_matrix.h"
#include "core/triangulation/triangulation.h"

namespace sbmpd {

TriangulationOptions ToTriangulationOptions(const TriangulationConfig& c);
AssociationOptions ToAssociationOptions(const TriangulationConfig& c);
// The joint weights are resolved from c.joint_weights (a built-in set or a file; throws
// sbmpd::Error naming the file for a bad one).
DistanceOptions ToDistanceOptions(const SimilarityConfig& c);
// The cut search of method.md section 7: the similarity's window and distance, the matching's
// thresholds.
CutSearchOptions ToCutSearchOptions(const StudyConfig& c);
// The same with the distance options already resolved (a comparison's, so a weights file is read
// once per run).
CutSearchOptions ToCutSearchOptions(const StudyConfig& c, const DistanceOptions& distance);
// The ROC protocols of method.md sections 6 and 6b: the poster's (normalised truth below
// evaluation.tgt_threshold) or, with `strict`, the truth in metres below evaluation.strict_m; the
// off-band protocols leave out |i - j| <= `exclude_band`, by default (< 0) 2m of the detector.
ProtocolOptions ToProtocolOptions(const StudyConfig& c, bool strict, int64_t exclude_band = -1);

// Loop lengths in frames at `fps` (the shortest loop is at least one frame); `top` loops per clip.
LoopOptions ToLoopOptions(const MatchingConfig& c, double fps, int top);

}  // namespace sbmpd
