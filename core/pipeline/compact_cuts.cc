#include "core/pipeline/compact_cuts.h"

#include <algorithm>
#include <functional>
#include <limits>
#include <string>
#include <utility>

#include "core/io/error.h"
#include "core/pipeline/streaming.h"

namespace sbmpd {
namespace stream {

// Sorts cuts by (i, j), as std::sort with that order would (no two share both): a least-significant-
// digit radix sort of the key (i - min i, j - min j), a band's few bits of i above j's, through a
// per-thread buffer (a band holds up to millions of cuts; its key has ~30 bits: 2 or 3 passes).
void SortByRowAndColumn(std::deque<Lone>& v) {
  const size_t n = v.size();
  if (n < 2) return;
  int32_t i0 = v[0].i, i1 = v[0].i, j0 = v[0].j, j1 = v[0].j;
  for (const Lone& c : v) i0 = std::min(i0, c.i), i1 = std::max(i1, c.i), j0 = std::min(j0, c.j), j1 = std::max(j1, c.j);
  auto bits = [](uint64_t span) { return span == 0 ? 0 : 64 - __builtin_clzll(span); };
  const int jb = bits(static_cast<uint64_t>(j1 - j0)), total = jb + bits(static_cast<uint64_t>(i1 - i0));
  auto key = [&](const Lone& c) {
    return (static_cast<uint64_t>(c.i - i0) << jb) | static_cast<uint64_t>(c.j - j0);
  };
  if (n < 256 || total == 0) {
    std::sort(v.begin(), v.end(), [&](const Lone& x, const Lone& y) { return key(x) < key(y); });
    return;
  }
  const int passes = (total + 12) / 13, digit = (total + passes - 1) / passes;
  thread_local std::vector<Lone> a, b;
  thread_local std::vector<size_t> count;
  a.assign(v.begin(), v.end());
  b.resize(n);
  count.resize(size_t{1} << digit);
  for (int p = 0; p < passes; ++p) {
    const int shift = p * digit;
    const uint64_t mask = (uint64_t{1} << digit) - 1;
    std::fill(count.begin(), count.end(), size_t{0});
    for (const Lone& c : a) ++count[(key(c) >> shift) & mask];
    size_t at = 0;
    for (size_t& c : count) at += std::exchange(c, at);
    for (const Lone& c : a) b[count[(key(c) >> shift) & mask]++] = c;
    a.swap(b);
  }
  std::copy(a.begin(), a.end(), v.begin());
}

}  // namespace stream

using stream::CutOf;
using stream::Lone;

// The non-compact cuts are read in groups of this many.
constexpr int64_t kCutsPerGroup = 1 << 16;

int64_t StreamingResult::CutGroups() const {
  if (!compact) return (static_cast<int64_t>(found.cuts.size()) + kCutsPerGroup - 1) / kCutsPerGroup;
  return static_cast<int64_t>(compact->groups.size());
}

void StreamingResult::ForEachCutIn(int64_t group, const std::function<void(const ClipCut&)>& f) const {
  if (group < 0 || group >= CutGroups()) throw Error("streaming: cut group " + std::to_string(group) + " out of range");
  if (!compact) {
    const size_t end = std::min(found.cuts.size(), static_cast<size_t>((group + 1) * kCutsPerGroup));
    for (size_t k = static_cast<size_t>(group * kCutsPerGroup); k < end; ++k) f(found.cuts[k]);
    return;
  }
  // The group's band of each block of its row clip, merged by (from_frame, to_clip, to_frame): the
  // blocks are in to_clip order, each band sorted by (from_frame, to_frame).
  const CompactCuts::Group& g = compact->groups[static_cast<size_t>(group)];
  const double mx = compact->max;
  struct Cursor {
    const CompactCuts::BlockCuts* block;
    const std::deque<Lone>* band;
    size_t k;
    const Lone* Get() const { return band && k < band->size() ? &(*band)[k] : nullptr; }
  };
  std::vector<Cursor> at;
  for (size_t b = g.first; b < g.last; ++b) {
    const CompactCuts::BlockCuts& blk = compact->blocks[b];
    const auto it = std::lower_bound(blk.band_index.begin(), blk.band_index.end(), g.band);
    const bool has = it != blk.band_index.end() && *it == g.band;
    at.push_back({&blk, has ? &blk.bands[static_cast<size_t>(it - blk.band_index.begin())] : nullptr, 0});
  }
  for (;;) {
    int32_t row = std::numeric_limits<int32_t>::max();
    for (const Cursor& c : at)
      if (const Lone* l = c.Get()) row = std::min(row, l->i);
    if (row == std::numeric_limits<int32_t>::max()) break;
    for (Cursor& cur : at)
      for (const Lone* l = cur.Get(); l && l->i == row; ++cur.k, l = cur.Get())
        f(CutOf(cur.block->p, cur.block->q, *l, mx));
  }
}

void StreamingResult::ForEachCut(const std::function<void(const ClipCut&)>& f) const {
  for (int64_t g = 0, n = CutGroups(); g < n; ++g) ForEachCutIn(g, f);
}

}  // namespace sbmpd
