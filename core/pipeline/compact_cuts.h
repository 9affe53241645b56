// The streaming search's cut storage (core/pipeline/streaming.cc): lone minima in 16 bytes, kept
// per block in bands of rows, sorted by a radix sort, and read back in the order of
// StreamingResult::ForEachCut. Internal to the streaming path.
#pragma once

#include <cstdint>
#include <deque>
#include <memory>
#include <vector>

#include "core/matching/match_points.h"

namespace sbmpd {
namespace stream {

// A lone minimum (the common candidate) of a known block: 16 bytes.
struct Lone {
  int32_t i, j;
  double v;
};

// The cut a lone minimum of block (p, q) stands for; its cost against the normaliser `max` (0: unset).
inline ClipCut CutOf(int p, int q, const Lone& l, double max) {
  return ClipCut{p, l.i, q, l.j, max > 0 ? l.v / max : 0.0, l.v};
}

// Sorts cuts by (i, j), as std::sort with that order would (no two share both): a least-significant-
// digit radix sort of the key (i - min i, j - min j), a band's few bits of i above j's, through a
// per-thread buffer (a band holds up to millions of cuts; its key has ~30 bits: 2 or 3 passes).
void SortByRowAndColumn(std::deque<Lone>& v);

// The lone cuts of one block per band of T rows (T the tile side): a tile's own cuts lie in one
// band and its mirror images in another, so Resolve thresholds and sorts the bands apart,
// in parallel, and their concatenation is the block's cuts in (from_frame, to_frame) order. A band
// is allocated when its first cut comes.
class BandedCuts {
 public:
  BandedCuts(int64_t rows, int64_t tile) : tile_(tile), bands_(static_cast<size_t>((rows + tile - 1) / tile)) {}
  std::deque<Lone>& Band(int64_t k) {
    std::unique_ptr<std::deque<Lone>>& b = bands_[static_cast<size_t>(k)];
    if (!b) b = std::make_unique<std::deque<Lone>>();
    return *b;
  }
  std::deque<Lone>& ForRow(int64_t i) { return Band(i / tile_); }
  int64_t bands() const { return static_cast<int64_t>(bands_.size()); }
  bool Has(int64_t k) const { return bands_[static_cast<size_t>(k)] != nullptr; }
  // The bands holding cuts, in row order, with their indices (this object is left empty).
  void Take(std::vector<int64_t>* index, std::vector<std::deque<Lone>>* out) {
    for (size_t k = 0; k < bands_.size(); ++k) {
      if (!bands_[k] || bands_[k]->empty()) continue;
      index->push_back(static_cast<int64_t>(k));
      out->push_back(std::move(*bands_[k]));
    }
    bands_.clear();
  }

 private:
  int64_t tile_;
  std::vector<std::unique_ptr<std::deque<Lone>>> bands_;
};

}  // namespace stream

// The cuts of every block, sorted by (from_frame, to_frame); blocks in (p, q) order.
struct CompactCuts {
  struct BlockCuts {
    int p = 0, q = 0;
    // Per band of rows in row order, each sorted: chunked, grows without copying (millions of cuts).
    // band_index[k] is bands[k]'s band (of T rows; empty bands are left out).
    std::vector<int64_t> band_index;
    std::vector<std::deque<stream::Lone>> bands;
  };
  std::vector<BlockCuts> blocks;
  // The groups ForEachCutIn reads: the blocks [first, last) of one row clip, their band `band`.
  struct Group {
    size_t first = 0, last = 0;
    int64_t band = 0;
  };
  std::vector<Group> groups;
  double max = 0;
};

}  // namespace sbmpd
