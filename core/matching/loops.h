// Loops (method.md section 7; Schödl et al. 2000 "video loops"): a cut back within one clip,
// A[i] -> A[j] with j < i, so that frames j+1 .. i play over and over (a walk cycle, an idle).
#pragma once

#include <cstdint>
#include <vector>

#include "core/matching/match_points.h"

namespace sbmpd {

struct Loop {
  int clip = 0;
  int64_t first = 0, last = 0;  // the frames that repeat: first = j + 1, last = i
  double cost = 0, distance_m = 0;
  int64_t length() const { return last - first + 1; }
};

struct LoopOptions {
  int64_t min_frames = 1;   // shortest acceptable loop (frames that repeat)
  int64_t max_frames = -1;  // longest; -1 = no limit
  int top = 5;              // how many per clip (<= 0: all)
};

// Loop options from lengths in seconds at `fps`: min_frames = ceil(min_length_s * fps) (at least
// 1), max_frames = floor(max_length_s * fps) (max_length_s < 0: no limit), saturated at kMaxFrames
// so that a huge length means "longer than any clip" rather than an overflowed, wrapped count.
// Throws sbmpd::Error for a NaN length or a non-positive fps.
LoopOptions LoopOptionsFromSeconds(double min_length_s, double max_length_s, double fps, int top);

// The best loops of clip `clip` among `cuts` (any clip set's cuts): backward cuts within the clip
// whose length lies in [min_frames, max_frames], cheapest first (ties: shorter, then earlier).
std::vector<Loop> FindLoops(const std::vector<ClipCut>& cuts, int clip, const LoopOptions& options);

}  // namespace sbmpd
