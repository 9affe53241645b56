#include "core/pipeline/stream_clips.h"

#include <utility>
#include <vector>

#include "core/io/error.h"

namespace sbmpd {

CutSearchResult StreamCutsInClipSet(const ClipSet& set, const StudyConfig& config, const StreamingOptions& options,
                                    StreamingStats* stats, CutSearchOptions* resolved) {
  const std::vector<int64_t> frames = ClipFrameCounts(set);
  const std::vector<int64_t> first = ClipFirstNodes(frames);  // checks the total against kMaxFrames
  // Several performers: the same count in every clip, each performer's clips laid end to end.
  const int people = set.clips.empty() ? 1 : set.clips[0].people;
  std::vector<std::vector<Pose>> all(static_cast<size_t>(people));
  for (auto& a : all) a.reserve(static_cast<size_t>(first.back()));
  for (const Clip& c : set.clips) {
    if (static_cast<int64_t>(c.skeleton.poses.size()) != c.frames)
      throw Error("clip " + Quoted(c.name), "its skeleton is not loaded (" + std::to_string(c.frames) + " frames declared, " +
                                               std::to_string(c.skeleton.poses.size()) + " read)");
    if (c.people != people || static_cast<int>(c.others.size()) != people - 1)
      throw Error("clip " + Quoted(c.name), std::to_string(c.people) + " performers, but clip " +
                                               Quoted(set.clips[0].name) + " has " + std::to_string(people) +
                                               " (a clip set's takes must have the same performers)");
    all[0].insert(all[0].end(), c.skeleton.poses.begin(), c.skeleton.poses.end());
    for (int p = 1; p < people; ++p)
      all[static_cast<size_t>(p)].insert(all[static_cast<size_t>(p)].end(), c.others[static_cast<size_t>(p - 1)].poses.begin(),
                                         c.others[static_cast<size_t>(p - 1)].poses.end());
  }
  StreamingOptions o = options;
  o.compact_cuts = false;
  StreamingResult r = people == 1 ? StreamCompare(all[0], nullptr, frames, config, o)
                                  : StreamComparePerformers(all, nullptr, frames, config, o);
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
