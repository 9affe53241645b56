// The streaming comparison (docs/streaming.md): the cuts of CompareSkeletons + FindCuts, the same
// to the last bit, without ever holding an n x n matrix. S is computed tile by tile (with the halo
// the temporal filter and the (2m+1)^2 local-minimum neighbourhood need), filtered and searched for
// local minima in the same pass; only the candidate cuts, the running maximum and O(frames) state
// are kept, so peak memory is bounded by a budget and independent of the length. `sbmpd
// matchpoints` and `sbmpd similarity` run it.
#pragma once

#include <atomic>
#include <cstdint>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "core/config/study_config.h"
#include "core/io/npy.h"
#include "core/matching/match_points.h"
#include "core/skeleton/skeleton.h"

namespace sbmpd {

// The default memory budget of the streaming path (the CLI's --memory): 2 GiB.
constexpr int64_t kDefaultStreamingMemoryBytes = int64_t{2} << 30;

// Receives the filtered matrix S' (metres) in tiles, every entry exactly once, from several
// threads at once: rows [row0, row0 + rows) x columns [col0, col0 + cols) of the whole matrix,
// values[r * stride + c].
class FilteredTileSink {
 public:
  virtual ~FilteredTileSink() = default;
  virtual void Put(int64_t row0, int64_t col0, int64_t rows, int64_t cols, const double* values, int64_t stride) = 0;
};

struct StreamingOptions {
  int64_t memory_bytes = kDefaultStreamingMemoryBytes;  // the budget the tile side is chosen from
  int64_t tile = 0;         // > 0: the tile side in frames (tests force small tiles); 0: from the budget
  int threads = 0;          // 0 = DefaultThreadCount()
  bool progress = false;    // progress lines (pairs done / total, rate, ETA) on stderr
  std::string progress_label = "compare";
  const std::atomic<bool>* cancel = nullptr;  // when it turns true: throws sbmpd::Error("interrupted")
  FilteredTileSink* sink = nullptr;           // receives S' (the full matrix only on request)
  int64_t heatmap_side = 0;  // > 0: min-pool S' to at most this many cells a side (StreamingResult::pooled)
  // true: the cuts stay in a compact form (16 bytes a cut instead of a ClipCut's 48), read with
  // StreamingResult::ForEachCut; found.cuts is left empty. For comparisons with millions of cuts.
  bool compact_cuts = false;
  // The options an earlier pass over the same config resolved (StreamingResult::resolved), so a
  // second pass reads no weights file again; null: resolved from the config.
  const CutSearchOptions* resolved = nullptr;
  // Exact pruning (docs/streaming.md "Pruning"): tiles whose lower bound rules out every cut are
  // not computed, nor, for the maximum, those whose upper bound is below the maximum found; the
  // cuts and the maximum are the same to the last bit. Off with --no-prune, and always off when
  // every entry is wanted (a sink, a heatmap) or the frames are not aligned (the bound needs it).
  bool prune = true;
};

struct CompactCuts;  // the cuts per clip block, 16 bytes each (streaming.cc)

struct StreamingStats {
  int64_t tile_side = 0;
  int64_t tiles = 0;             // tiles computed in the pass (a self-comparison: the upper triangle)
  int64_t recomputed_tiles = 0;  // tiles computed again once the maximum was known (docs/streaming.md)
  int64_t plateau_seeds = 0;     // candidates resolved at the end by the flat-basin search
  int64_t ambiguous = 0;         // lone candidates whose test depended on the plateau tolerance
  int64_t candidates_kept = 0;   // candidate cuts held at the end of the pass
  int64_t pairs_computed = 0;    // distance entries computed (tiles with their halos, plateau regions)
  bool pruned = false;           // the exact pruning ran (StreamingOptions::prune and it applies)
  int64_t tiles_total = 0;       // the tiles of the comparison (what `tiles` is without pruning)
  int64_t tiles_skipped = 0;     // tiles the bound ruled out for cuts (not computed in the pass)
  int64_t tiles_for_max = 0;     // of those, computed for the maximum of S' only
  double pairs_share = 1;        // share of the matrix's entries whose tiles were computed
};

struct StreamingResult {
  CutSearchResult found;               // exactly FindCuts(CompareSkeletons(...)) (cuts empty with compact_cuts)
  int64_t cut_count = 0;               // found's cuts, also with compact_cuts
  // Every cut, in found.cuts' order (from_clip, from_frame, to_clip, to_frame), with or without
  // compact_cuts.
  void ForEachCut(const std::function<void(const ClipCut&)>& f) const;
  // The same cuts in CutGroups() consecutive groups, read one group at a time: ForEachCutIn(0), ...,
  // ForEachCutIn(CutGroups() - 1) is ForEachCut. Groups are independent, so a writer may format
  // several in parallel (a group is one band of rows of one row clip, or 65,536 cuts).
  int64_t CutGroups() const;
  void ForEachCutIn(int64_t group, const std::function<void(const ClipCut&)>& f) const;
  std::shared_ptr<const CompactCuts> compact;
  std::vector<int64_t> row_clips, col_clips;
  bool same_sequence = false;
  int64_t rows = 0, cols = 0;
  double max_filtered_m = 0;           // max of S' (Comparison::max_filtered_m)
  int64_t undefined = 0;               // NaN entries of S' (Comparison::undefined)
  // With heatmap_side: pooled(r, c) = min of the finite S' over rows [r f, (r+1) f) x columns
  // [c f, (c+1) f), f = pool_factor (NaN when none is finite).
  MatrixRM pooled;
  int64_t pool_factor = 1;
  StreamingStats stats;
  // What the run resolved from the config and used: the window, the thresholds, the joint weights
  // of the distance and of the gate (record these, do not resolve the config again).
  CutSearchOptions resolved;
};

// CompareSkeletons(a, b, a_clips, config) followed by FindCuts, streamed (same arguments, same
// errors). Throws sbmpd::Error when the frames alone do not fit the memory budget, when the
// candidate cuts outgrow it (say which settings bound them), or when cancelled.
StreamingResult StreamCompare(const std::vector<Pose>& a, const std::vector<Pose>* b,
                              const std::vector<int64_t>& a_clips, const StudyConfig& config,
                              const StreamingOptions& options = {});

// Several performers (issue 26): takes whose performer k of A is performer k of B (paired by id:
// the same person carries on through a cut; a best assignment would swap people at it). The joint
// S'(i, j) is the largest of the performers' S'_k(i, j), the worst of them, and the cuts are its
// local minima below the threshold on S' / max(S'), with the cut gate passed by every performer;
// the cost of a cut is its joint S' over the joint maximum. One performer is StreamCompare. Every
// performer of a take must have the take's frame count. Not pruned yet.
StreamingResult StreamComparePerformers(const std::vector<std::vector<Pose>>& a,
                                        const std::vector<std::vector<Pose>>* b, const std::vector<int64_t>& a_clips,
                                        const StudyConfig& config, const StreamingOptions& options = {});

// The tile side the streaming path uses for a budget, a thread count and the window m.
int64_t StreamingTileSide(int64_t memory_bytes, int threads, int window_m);

// "2G", "512M", "64k", "1.5G" or a plain number of bytes (K/M/G/T/P/E binary, optional trailing
// "B" or "iB"), at least 1M and less than 8E (what an int64 holds); throws sbmpd::Error naming
// `what` otherwise.
int64_t ParseMemorySize(const std::string& text, const std::string& what = "--memory");

}  // namespace sbmpd
