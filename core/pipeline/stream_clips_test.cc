#include "core/pipeline/stream_clips.h"

#include <gtest/gtest.h>

#include <atomic>
#include <string>
#include <vector>

#include "core/io/error.h"
#include "core/matching/motion_graph.h"
#include "core/pipeline/options.h"
#include "core/pipeline/test_poses.h"

namespace sbmpd {
namespace {

ClipSet MakeSet(const std::vector<std::vector<Pose>>& clips) {
  ClipSet set;
  for (size_t k = 0; k < clips.size(); ++k) {
    sbmpd::Clip c;
    c.name = "take" + std::to_string(k);
    c.skeleton.poses = clips[k];
    c.frames = static_cast<int64_t>(clips[k].size());
    set.clips.push_back(std::move(c));
  }
  return set;
}

// The streamed clip-set cuts equal FindCutsInClipSet's (one clip pair at a time, dense) exactly:
// frames, clips, S' and cost to the last bit, and the normaliser.
void ExpectSameAsPairwise(const ClipSet& set, const StudyConfig& config, int64_t tile) {
  const CutSearchResult want = FindCutsInClipSet(set, ToCutSearchOptions(config));
  StreamingOptions o;
  o.tile = tile;
  StreamingStats stats;
  const CutSearchResult got = StreamCutsInClipSet(set, config, o, &stats);
  EXPECT_EQ(got.max_filtered_distance_m, want.max_filtered_distance_m) << "tile " << tile;
  ASSERT_EQ(got.cuts.size(), want.cuts.size()) << "tile " << tile << ", m " << config.similarity.window_m;
  for (size_t k = 0; k < want.cuts.size(); ++k)
    ASSERT_EQ(got.cuts[k], want.cuts[k]) << "cut " << k << ": got clip " << got.cuts[k].from_clip << " frame "
                                         << got.cuts[k].from_frame << " -> clip " << got.cuts[k].to_clip << " frame "
                                         << got.cuts[k].to_frame << ", want clip " << want.cuts[k].from_clip
                                         << " frame " << want.cuts[k].from_frame << " -> clip " << want.cuts[k].to_clip
                                         << " frame " << want.cuts[k].to_frame;
  if (tile > 0) EXPECT_EQ(stats.tile_side, tile);
}

TEST(StreamClips, SeveralTakesWithMissingJointsMatchThePairwiseSearch) {
  // Four takes, one of them empty, turned differently, with missing joints and whole missing frames.
  const ClipSet set = MakeSet({NoisyWalk(120, 21, 0.0, true), NoisyWalk(95, 22, 0.7, true), {},
                               NoisyWalk(140, 23, -1.2, true), NoisyWalk(60, 24, 2.0, false)});
  for (const char* w : {"uniform", "body-surface"})
    for (int m : {0, 2, 5})
      for (int64_t tile : {16, 47, 512}) {
        ExpectSameAsPairwise(set, TestConfig(m, w, 0.3, 0.05), tile);
        ExpectSameAsPairwise(set, TestConfig(m, w, 1.0, 0.0), tile);  // every local minimum a cut
      }
  // The case has cuts between takes, not only within them.
  const CutSearchResult r = StreamCutsInClipSet(set, TestConfig(2, "uniform", 1.0, 0.0), {});
  int64_t between = 0;
  for (const ClipCut& c : r.cuts) between += c.from_clip != c.to_clip;
  EXPECT_GT(between, 10);
}

TEST(StreamClips, FlatBasinsAcrossTakesAndTilesMatchThePairwiseSearch) {
  // Frames held still: flat basins of S' within and between takes, many cut by tile edges.
  const ClipSet set = MakeSet({NoisyWalk(130, 25, 0.0, false, 23), NoisyWalk(110, 26, 0.4, false, 19),
                               NoisyWalk(90, 27, 0.0, true, 29)});
  for (int m : {0, 2, 5})
    for (int64_t tile : {16, 33, 512}) {
      ExpectSameAsPairwise(set, TestConfig(m, "uniform", 1.0, 0.0), tile);
      ExpectSameAsPairwise(set, TestConfig(m, "body-surface", 0.4, 0.05), tile);
    }
  StreamingOptions o;
  o.tile = 16;
  StreamingStats stats;
  StreamCutsInClipSet(set, TestConfig(2, "uniform", 1.0, 0.0), o, &stats);
  EXPECT_GT(stats.plateau_seeds, 0);  // the case does exercise the basin search
}

TEST(StreamClips, MotionGraphFromStreamedCutsEqualsTheDenseOne) {
  const ClipSet set = MakeSet({NoisyWalk(150, 28, 0.0, true), NoisyWalk(120, 29, 0.9, true)});
  const StudyConfig c = TestConfig(2, "uniform", 0.4, 0.0);
  const CutSearchOptions co = ToCutSearchOptions(c);
  const MotionGraph want = BuildMotionGraph(set, co);
  const MotionGraph got = BuildMotionGraph(set, StreamCutsInClipSet(set, c, {}), co);
  EXPECT_GT(want.cuts.size(), 0u);
  EXPECT_EQ(MotionGraphJson(got), MotionGraphJson(want));
}

TEST(StreamClips, UnloadedSkeletonsBudgetAndCancelAreErrors) {
  ClipSet set = MakeSet({NoisyWalk(80, 30, 0.0, false), NoisyWalk(60, 31, 0.0, false)});
  const StudyConfig c = TestConfig(2, "uniform", 0.3, 0.05);
  ClipSet layout_only = set;
  layout_only.clips[1].skeleton.poses.clear();  // a layout read without its skeletons
  EXPECT_THROW(StreamCutsInClipSet(layout_only, c, {}), Error);
  StreamingOptions tiny;
  tiny.memory_bytes = 64 << 10;  // the frames alone need more than a quarter of it
  EXPECT_THROW(StreamCutsInClipSet(set, c, tiny), Error);
  std::atomic<bool> cancel{true};
  StreamingOptions cancelled;
  cancelled.cancel = &cancel;
  try {
    StreamCutsInClipSet(set, c, cancelled);
    FAIL() << "not cancelled";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("interrupted"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace sbmpd
