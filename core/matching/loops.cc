#include "core/matching/loops.h"

#include <algorithm>
#include <cmath>
#include <tuple>

#include "core/io/checked_math.h"
#include "core/io/error.h"
#include "core/io/limits.h"

namespace sbmpd {

LoopOptions LoopOptionsFromSeconds(double min_length_s, double max_length_s, double fps, int top) {
  if (!(fps > 0) || !std::isfinite(fps)) throw Error("loops: the frame rate must be a positive number");
  if (std::isnan(min_length_s) || std::isnan(max_length_s)) throw Error("loops: a loop length is not a number");
  LoopOptions o;
  o.min_frames = std::max<int64_t>(1, *SaturatingCeil(min_length_s * fps - 1e-9, 0, kMaxFrames));
  o.max_frames = max_length_s < 0 ? -1 : *SaturatingFloor(max_length_s * fps + 1e-9, 0, kMaxFrames);
  o.top = top;
  return o;
}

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
