// The detector's method, assembled once (method.md sections 4, 5 and 7): skeletons -> aligned
// frame distance S -> temporal filter per clip block -> S' and its maximum -> match points.
// `sbmpd similarity`, `sbmpd matchpoints`, the benchmark and the Python bindings all run this.
// (The dense clip-set search, FindCutsInClipSet, computes the same per pair of clips to hold one
// pair's matrix at a time; graph / loops / compose stream it, core/pipeline/stream_clips.h.)
#pragma once

#include <cstdint>
#include <vector>

#include "core/config/study_config.h"
#include "core/evaluation/protocols.h"
#include "core/io/npy.h"
#include "core/matching/clip_set.h"
#include "core/matching/match_points.h"
#include "core/skeleton/skeleton.h"

namespace sbmpd {

struct Comparison {
  MatrixRM filtered;                 // S' in metres (summed joint distance), NaN = undefined
  std::vector<int64_t> row_clips;    // frame counts of the clips concatenated along the rows
  std::vector<int64_t> col_clips;    // ... and along the columns
  bool same_sequence = false;        // rows and columns are the same frames (a self-comparison)
  double max_filtered_m = 0;         // the normaliser: max of S' over the whole matrix
  int64_t undefined = 0;             // entries of S' that are NaN
  DistanceOptions distance;          // what S was computed with (the resolved joint weights)

  // S' / max(S'), in [0, 1] (the poster's normalised score); NaN stays NaN.
  MatrixRM Normalized() const;
};

// Compares `a` with `b`, or with itself when `b` is null. `a_clips` (optional) are the frame
// counts of clips concatenated in `a` (a clip set laid end to end; then `b` must be null): the
// temporal filter then runs within each block and never across a clip boundary. Throws
// sbmpd::Error when a_clips does not add up to the frames of `a`, or when the matrices would be over
// the dense limit (CheckDenseSize). StreamCompare (core/pipeline/streaming.h) gives the same cuts in
// bounded memory.
Comparison CompareSkeletons(const std::vector<Pose>& a, const std::vector<Pose>* b,
                            const std::vector<int64_t>& a_clips, const StudyConfig& config);

// Throws sbmpd::Error (suggesting the streaming path, core/pipeline/streaming.h) when a dense
// rows x cols comparison is over kMaxMatrixCells (core/io/limits.h); CompareSkeletons checks it
// before it allocates anything.
void CheckDenseSize(int64_t rows, int64_t cols);

// The clip layout of a concatenated skeleton `a` (read from `a_path`): a clip set JSON
// (ReadClipSet without skeletons) whose frame counts must add up to a's frames. Throws
// sbmpd::Error naming the JSON file otherwise.
ClipSet ReadClipLayout(const std::filesystem::path& clips_json, int64_t a_frames, const std::string& a_path);
std::vector<int64_t> ClipFrames(const ClipSet& layout);

// The evaluation's blocks (core/evaluation/protocols.h) of a clip set JSON (ReadClipSet without
// skeletons: names and frame counts, laid end to end, as `sbmpd tgt --clips` writes it). Throws
// sbmpd::Error naming the file for a bad clip set (ReadClipSet: none, a duplicate name, ...) or a
// clip of no frames.
std::vector<ClipBlock> ReadClipBlocks(const std::filesystem::path& clips_json);

// The match points of a comparison of `a` with `b` (null: itself; as given to CompareSkeletons)
// (method.md section 7): the local minima of each block of S', normalised by max(S'), below
// matching.threshold and passing the cut gate (matching.max_mean_joint_m with
// matching.gate_joint_weights, core/matching/cut_gate.h). The distance options are the
// comparison's own (not resolved from `config` again).
CutSearchResult FindCuts(const Comparison& comparison, const StudyConfig& config, const std::vector<Pose>& a,
                         const std::vector<Pose>* b);

}  // namespace sbmpd
