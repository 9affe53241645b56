// The frame-to-frame distance matrix S(a, b) of two skeleton sequences (method.md section 4, with
// the per-joint weights of docs/joint-weights.md),
// computed multithreaded with a vectorised float kernel for frame pairs whose 25 joints are all
// present (the common case) and the exact double-precision AlignedDistance otherwise.
#pragma once

#include <memory>
#include <vector>

#include "core/io/npy.h"
#include "core/similarity/alignment.h"
#include "core/similarity/joint_weights.h"
#include "core/skeleton/skeleton.h"

namespace sbmpd {

struct DistanceOptions {
  bool align = true;  // similarity.align; false: the "no alignment" ablation (raw world distances)
  int min_common_joints = kMinCommonJoints;  // similarity.min_common_joints
  int threads = 0;    // 0 = DefaultThreadCount()
  JointWeights weights = DefaultJointWeights();  // similarity.joint_weights: per-joint weights of the alignment and the distance
};

// Rows = frames of a, columns = frames of b; NaN where undefined (< min_common_joints common).
// When `b` is the same object as `a`, computes the upper triangle and mirrors it, so the result
// is exactly symmetric.
MatrixRM DistanceMatrix(const std::vector<Pose>& a, const std::vector<Pose>& b,
                        const DistanceOptions& options = {});

// The prepared frames of a comparison (centred, packed for the vectorised kernel), from which any
// entry of S is computed without the full matrix (the streaming path, core/pipeline/streaming.h).
// Row(i, j0, j1) gives exactly the values DistanceMatrix(a, b) puts in row i (same kernel, same
// rounding); DistanceMatrix itself is built on it. When `b` is the same object as `a`,
// DistanceMatrix fills only j >= i with Row and mirrors the rest, so a caller wanting identical
// values below the diagonal takes Row(j, i, i + 1) for (i, j), j < i. `a`, `b` and the options'
// weights must outlive the kernel.
//
// The kernel computes 32 columns at a time (a block); a Row over [j0, j1) computes every block
// that [j0, j1) touches in full. `column_phase` (0..31) shifts the blocks: block k holds the
// columns 32 k - column_phase + [0, 32), so a caller whose rows start at columns
// j0 = 32 t - column_phase computes no lane it does not use at the left end (the streaming
// path's tiles start their halo there). The values do not depend on it (every lane's arithmetic
// is the same).
class DistanceKernel {
 public:
  DistanceKernel(const std::vector<Pose>& a, const std::vector<Pose>& b, const DistanceOptions& options = {},
                 int column_phase = 0);
  ~DistanceKernel();
  DistanceKernel(const DistanceKernel&) = delete;
  DistanceKernel& operator=(const DistanceKernel&) = delete;
  // out[j - j0] = S(i, j) for j in [j0, j1) as computed from row i (thread-safe).
  void Row(int64_t i, int64_t j0, int64_t j1, double* out) const;
  int64_t rows() const;
  int64_t cols() const;
  // Bytes the kernel holds per frame of a and of b (memory budgets, core/pipeline/streaming.h).
  static int64_t PreparedBytesPerFrame();

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

// Single-threaded reference built on AlignedDistance only (benchmarks and tests compare to it).
MatrixRM DistanceMatrixReference(const std::vector<Pose>& a, const std::vector<Pose>& b,
                                 const DistanceOptions& options = {});

}  // namespace sbmpd
