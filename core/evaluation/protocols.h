// The evaluation protocols of method.md sections 6 and 6b over a score matrix S' (the detector's
// filtered distance, lower = more similar) and a truth matrix T (the filtered TGT) whose rows and
// columns are the frames of several clips concatenated in order (`ClipBlock`s).
//
// Samples are unordered pairs of distinct frames (i < j); a pair where S' or T is NaN is left out
// and counted as undefined.
//   - all_pairs: every pair over all clips together; S' and T normalised by their maximum over
//     the whole matrix (the poster's "all pairwise", 0.972).
//   - self_similarity: the pairs within each clip, pooled into one ROC; each clip's block of S' and
//     of T normalised by that block's maximum (each clip's self-similarity matrix is the matrix
//     under study; the poster's 0.988).
//   - self_similarity_off_band: the same with the trivial band |i - j| <= exclude_band left out
//     (default 2m = 4: adjacent frames are similar by construction).
//   - per_clip: self_similarity and its off-band version for each clip alone.
// Truth: positive when normalised T < threshold (the poster's protocol, 0.3), or, with
// truth_is_metres, when T itself (metres, not normalised) < strict_m (the strict protocol, 0.05).
// The score's scale never changes a single ROC, but it does change a pooled one: under the
// poster's protocol each clip's block of S' is normalised by its own maximum (like its truth);
// under the strict protocol, whose truth is absolute (metres), S' keeps one scale for all clips
// (normalised by the global maximum), so one threshold on S' means the same in every clip.
#pragma once

#include <filesystem>
#include <map>
#include <string>
#include <vector>

#include "core/evaluation/roc.h"
#include "core/io/npy.h"

namespace sbmpd {

struct ClipBlock {
  std::string name;
  int64_t begin = 0, end = 0;  // rows/cols [begin, end) of the concatenated matrices
  int64_t frames() const { return end - begin; }
};

// (The blocks of a clip set file: ReadClipBlocks, core/pipeline/compare.h.)

// One block covering all n frames ("all").
std::vector<ClipBlock> SingleBlock(int64_t n);

struct ProtocolOptions {
  double threshold = 0.3;  // evaluation.tgt_threshold: positive when normalised truth < threshold
  bool truth_is_metres = false;
  double strict_m = 0.05;  // evaluation.strict_m: positive when truth (metres) < strict_m
  int64_t exclude_band = 4;  // TrivialBand(similarity.window_m): |i - j| <= exclude_band left out of the off-band protocols
};

struct ProtocolRoc {
  RocSamples samples;  // kept for pooling; cleared by EvaluateProtocols when not needed
  RocResult roc;
};

struct ProtocolReport {
  ProtocolRoc all_pairs, self_similarity, self_similarity_off_band;
  std::map<std::string, ProtocolRoc> per_clip, per_clip_off_band;
  std::vector<std::string> clip_order;
};

// Collects the samples of the pairs (i, j), i < j, rows [r0, r1) x cols [c0, c1) of the
// concatenated matrices; same_block restricts to j > i (a diagonal block) and applies
// exclude_band when off_band. score_scale and truth_scale divide the values (normalisation).
void CollectPairs(const MatrixRM& score, const MatrixRM& truth, const ClipBlock& rows, const ClipBlock& cols,
                  bool same_block, bool off_band, double score_scale, double truth_scale,
                  const ProtocolOptions& options, RocSamples* out);

// Every protocol at once. Throws sbmpd::Error when the shapes differ, the blocks do not cover the
// matrix, or all_pairs or self_similarity has an empty class; the off-band pool and a clip alone
// with an empty class get a NaN AUC instead.
ProtocolReport EvaluateProtocols(const MatrixRM& score, const MatrixRM& truth, const std::vector<ClipBlock>& blocks,
                                 const ProtocolOptions& options, bool with_points = true);

// Largest finite entry of the block rows x cols (0 when none).
double BlockMax(const MatrixRM& m, const ClipBlock& rows, const ClipBlock& cols);

}  // namespace sbmpd
