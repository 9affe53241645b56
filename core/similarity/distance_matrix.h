// The frame-to-frame distance matrix S(a, b) of two skeleton sequences (method.md section 4, with
// the per-joint weights of docs/joint-weights.md),
// computed multithreaded with a vectorised float kernel for frame pairs whose 25 joints are all
// present (the common case) and the exact double-precision AlignedDistance otherwise.
#pragma once

#include <vector>

#include "core/config/study_config.h"
#include "core/io/npy.h"
#include "core/similarity/joint_weights.h"
#include "core/skeleton/skeleton.h"

namespace sbmpd {

struct DistanceOptions {
  bool align = true;  // false: the "no alignment" ablation (raw world distances)
  int min_common_joints = DefaultStudyConfig().similarity.min_common_joints;
  int threads = 0;    // 0 = DefaultThreadCount()
  JointWeights weights;  // per-joint weights of the alignment and the distance (default uniform)
};

// Rows = frames of a, columns = frames of b; NaN where undefined (< min_common_joints common).
// When `b` is the same object as `a`, computes the upper triangle and mirrors it, so the result
// is exactly symmetric.
MatrixRM DistanceMatrix(const std::vector<Pose>& a, const std::vector<Pose>& b,
                        const DistanceOptions& options = {});

// Single-threaded reference built on AlignedDistance only (benchmarks and tests compare to it).
MatrixRM DistanceMatrixReference(const std::vector<Pose>& a, const std::vector<Pose>& b,
                                 const DistanceOptions& options = {});

}  // namespace sbmpd
