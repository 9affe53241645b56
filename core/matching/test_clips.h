// A small labelled clip set for tests and fuzzing: one 100-frame clip at 10 fps labelled
// start 0..29, walk 30..69, stop 70..99.
#pragma once

#include "core/matching/clip_set.h"

namespace sbmpd {

inline ClipSet StartWalkStop() {
  ClipSet set;
  Clip c;
  c.name = "sws";
  c.frames = 100;
  c.fps = 10;
  c.labels["start"] = {{0, 29}};
  c.labels["walk"] = {{30, 69}};
  c.labels["stop"] = {{70, 99}};
  set.clips.push_back(c);
  return set;
}

}  // namespace sbmpd
