#include "core/pipeline/stream_clips.h"

#include <utility>
#include <vector>

#include "core/io/error.h"

namespace sbmpd {

CutSearchResult StreamCutsInClipSet(const ClipSet& set, const StudyConfig& config, const StreamingOptions& options,
                                    StreamingStats* stats, CutSearchOptions* resolved) {
  const std::vector<int64_t> frames = ClipFrameCounts(set);
  const std::vector<int64_t> first = ClipFirstNodes(frames);  // checks the total against kMaxFrames
  std::vector<Pose> all;
  all.reserve(static_cast<size_t>(first.back()));
  for (const Clip& c : set.clips) {
    if (static_cast<int64_t>(c.skeleton.poses.size()) != c.frames)
      throw Error("clip " + Quoted(c.name), "its skeleton is not loaded (" + std::to_string(c.frames) + " frames declared, " +
                                               std::to_string(c.skeleton.poses.size()) + " read)");
    all.insert(all.end(), c.skeleton.poses.begin(), c.skeleton.poses.end());
  }
  StreamingOptions o = options;
  o.compact_cuts = false;
  StreamingResult r = StreamCompare(all, nullptr, frames, config, o);
  if (stats) *stats = r.stats;
  if (resolved) *resolved = r.resolved;
  return std::move(r.found);
}

MotionGraph StreamMotionGraph(const ClipSet& set, const StudyConfig& config, const StreamingOptions& options) {
  CutSearchOptions resolved;
  CutSearchResult found = StreamCutsInClipSet(set, config, options, nullptr, &resolved);
  return BuildMotionGraph(set, std::move(found), resolved);
}

}  // namespace sbmpd
