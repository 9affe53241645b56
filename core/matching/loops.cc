#include "core/matching/loops.h"

#include <algorithm>
#include <tuple>

namespace sbmpd {

std::vector<Loop> FindLoops(const std::vector<ClipCut>& cuts, int clip, const LoopOptions& options) {
  std::vector<Loop> loops;
  for (const ClipCut& c : cuts) {
    if (c.from_clip != clip || c.to_clip != clip || c.to_frame >= c.from_frame) continue;
    Loop l;
    l.clip = clip;
    l.first = c.to_frame + 1;
    l.last = c.from_frame;
    l.cost = c.cost;
    l.distance_m = c.distance_m;
    if (l.length() < options.min_frames) continue;
    if (options.max_frames >= 0 && l.length() > options.max_frames) continue;
    loops.push_back(l);
  }
  std::sort(loops.begin(), loops.end(), [](const Loop& a, const Loop& b) {
    return std::make_tuple(a.cost, a.length(), a.first) < std::make_tuple(b.cost, b.length(), b.first);
  });
  if (options.top > 0 && static_cast<int>(loops.size()) > options.top) loops.resize(options.top);
  return loops;
}

}  // namespace sbmpd
