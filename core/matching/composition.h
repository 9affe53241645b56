// Composition (method.md section 7): a script such as `start_walk -> walk(>=10s) -> stop` turned
// into the cheapest path through the frame graph of a clip set (natural successors + cuts) that
// plays each step's frames in order, for the step's duration.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "core/matching/clip_set.h"
#include "core/matching/match_points.h"
#include "core/matching/playlist.h"

namespace sbmpd {

// A duration bound: `value` seconds, or frames when `in_frames`. Negative value = no bound.
struct DurationBound {
  double value = -1;
  bool in_frames = false;
  bool set() const { return value >= 0; }
};

// One step: the name of a label (a set of clip ranges) or of a whole clip, and its duration.
struct ScriptStep {
  std::string name;
  DurationBound min, max;
  std::string text;  // as written, for messages
};

// Parses a script. Text form: steps separated by "->" (newlines are spaces, '#' starts a comment),
// each `name` or `name(BOUND[, BOUND])` with BOUND one of `>=X`, `<=X`, `=X`, `X..Y`, and X a
// number with unit `s` (seconds, the default) or `f` (frames), e.g. `walk(>=10s)`,
// `idle(2s..4s)`, `turn(<=90f)`. JSON form (text starting with '{'):
// {"steps": [{"name": "walk", "min_s": 10, "max_s": 20, "min_frames": 0, "max_frames": 300}]}.
// Throws sbmpd::Error("<source>: step N '<text>': <problem>") on a malformed step.
std::vector<ScriptStep> ParseScript(const std::string& text, const std::string& source_name = "script");

struct ComposeOptions {
  int64_t blend_margin_frames = 4;  // matching.blend_margin: crossfade half-width at each cut (see PlaylistEntry)
  int64_t max_states = 60000000;    // guard on the search's size (frames x duration counter)
};

// The cheapest playlist satisfying the script: it starts at the first frame of a range of the
// first step and ends at the last frame of a range of the last step; within a step it plays that
// step's frames only, following natural successors (cost 0) and cuts (cost = normalised S'),
// for at least `min` and at most `max` of the step's frames; a step is left (to the next step's
// frames) by a natural successor or a cut. Cheapest = lowest total cut cost, then fewest cuts, then
// fewest frames (Dijkstra over (step, frame, frames played in the step) states). Uses the full
// graph, not its strongly connected component: a script's start and stop are not on cycles.
// All clips must share one frame rate. Throws sbmpd::Error naming the step that cannot be
// satisfied and why (unknown name, cannot be entered, too short, cannot reach the end).
// The script's problems that need no cuts, checked before the (long) cut search: no clips or no
// steps, clips of different frame rates, a step naming neither a label nor a clip. Throws
// sbmpd::Error naming the step; Compose runs it first.
void CheckScript(const ClipSet& clips, const std::vector<ScriptStep>& script);

Playlist Compose(const ClipSet& clips, const std::vector<ClipCut>& cuts, const std::vector<ScriptStep>& script,
                 const ComposeOptions& options, const std::string& script_text = "");

}  // namespace sbmpd
