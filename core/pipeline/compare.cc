#include "core/pipeline/compare.h"

#include <cmath>

#include "core/io/error.h"
#include "core/io/limits.h"
#include "core/matching/cut_gate.h"
#include "core/pipeline/evaluate.h"
#include "core/pipeline/options.h"
#include "core/similarity/distance_matrix.h"
#include "core/similarity/temporal_filter.h"

namespace sbmpd {

MatrixRM Comparison::Normalized() const {
  return max_filtered_m > 0 ? MatrixRM(filtered / max_filtered_m) : filtered;
}

void CheckDenseSize(int64_t rows, int64_t cols) {
  const int64_t cells = rows * cols;  // both < 2^31: no overflow
  if (cells <= kMaxMatrixCells) return;
  throw Error("dense comparison", std::to_string(rows) + " x " + std::to_string(cols) + " frames would hold " +
                                      std::to_string(3 * cells * 8 >> 30) + " GiB of matrices (over the limit of " +
                                      std::to_string(kMaxMatrixCells) +
                                      " cells, docs/limits.md): use the streaming path (sbmpd matchpoints, "
                                      "sbmpd similarity without -o; docs/streaming.md)");
}

Comparison CompareSkeletons(const std::vector<Pose>& a, const std::vector<Pose>* b,
                            const std::vector<int64_t>& a_clips, const StudyConfig& config) {
  if (!a_clips.empty() && b) throw Error("a clip layout describes the rows' clips only: compare A with itself");
  Comparison c;
  c.same_sequence = b == nullptr;
  const std::vector<Pose>& columns = b ? *b : a;
  c.row_clips = a_clips.empty() ? std::vector<int64_t>{static_cast<int64_t>(a.size())} : a_clips;
  c.col_clips = b ? std::vector<int64_t>{static_cast<int64_t>(b->size())} : c.row_clips;
  CheckClipLayout(c.row_clips, static_cast<int64_t>(a.size()), "clip layout");
  CheckDenseSize(static_cast<int64_t>(a.size()), static_cast<int64_t>(columns.size()));
  c.distance = ToDistanceOptions(config.similarity);
  const MatrixRM S = DistanceMatrix(a, columns, c.distance);
  c.filtered = TemporalFilterBlocks(S, c.row_clips, c.col_clips, config.similarity.window_m);
  c.max_filtered_m = 0;
  for (int64_t k = 0; k < c.filtered.size(); ++k) {
    const double v = c.filtered.data()[k];
    if (std::isnan(v)) ++c.undefined;
    else if (std::isfinite(v) && v > c.max_filtered_m) c.max_filtered_m = v;
  }
  return c;
}

ClipSet ReadClipLayout(const std::filesystem::path& clips_json, int64_t a_frames, const std::string& a_path) {
  ClipSet layout = ReadClipSet(clips_json, /*load_skeletons=*/false);
  if (layout.TotalFrames() != a_frames)
    throw Error(clips_json.string(), "the clips hold " + std::to_string(layout.TotalFrames()) + " frames but " +
                                         a_path + " has " + std::to_string(a_frames));
  return layout;
}

std::vector<ClipBlock> ReadClipBlocks(const std::filesystem::path& clips_json) {
  const ClipSet set = ReadClipSet(clips_json, /*load_skeletons=*/false);
  std::vector<ClipBlock> blocks;
  int64_t begin = 0;
  for (const Clip& c : set.clips) {
    if (c.frames <= 0) throw Error(clips_json.string(), "clip '" + c.name + "' has no frames");
    blocks.push_back({c.name, begin, begin + c.frames});
    begin += c.frames;
  }
  return blocks;
}

std::vector<int64_t> ClipFrames(const ClipSet& layout) {
  std::vector<int64_t> frames;
  for (const Clip& c : layout.clips) frames.push_back(c.frames);
  return frames;
}

CutSearchResult FindCuts(const Comparison& comparison, const StudyConfig& config, const std::vector<Pose>& a,
                         const std::vector<Pose>* b) {
  const CutSearchOptions options = ToCutSearchOptions(config, comparison.distance);
  const CutGate gate = CutGate::ForComparison(a, b, b ? std::vector<int64_t>{} : comparison.row_clips, options);
  return FindCutsInBlocks(comparison.filtered, comparison.row_clips, comparison.col_clips, comparison.same_sequence,
                          options, &gate);
}

}  // namespace sbmpd
