#include "core/matching/motion_graph.h"

#include <gtest/gtest.h>

#include <unistd.h>

#include <algorithm>
#include <filesystem>

#include <nlohmann/json.hpp>

#include "core/io/atomic_file.h"
#include "core/io/error.h"

namespace sbmpd {
namespace {

void Csr(int64_t n, const std::vector<std::pair<int64_t, int64_t>>& edges, std::vector<int64_t>* offsets,
         std::vector<int64_t>* targets) {
  auto sorted = edges;
  std::sort(sorted.begin(), sorted.end());
  offsets->assign(n + 1, 0);
  targets->clear();
  for (const auto& e : sorted) {
    ++(*offsets)[e.first + 1];
    targets->push_back(e.second);
  }
  for (int64_t v = 0; v < n; ++v) (*offsets)[v + 1] += (*offsets)[v];
}

TEST(MotionGraph, TarjanFindsComponents) {
  std::vector<int64_t> off, tgt;
  Csr(6, {{0, 1}, {1, 2}, {2, 0}, {2, 3}, {3, 4}, {4, 3}, {4, 5}}, &off, &tgt);
  int64_t count = 0;
  const auto comp = StronglyConnectedComponents(off, tgt, &count);
  EXPECT_EQ(count, 3);
  EXPECT_EQ(comp[0], comp[1]);
  EXPECT_EQ(comp[1], comp[2]);
  EXPECT_EQ(comp[3], comp[4]);
  EXPECT_NE(comp[0], comp[3]);
  EXPECT_NE(comp[5], comp[3]);
  // Reverse topological order: the sink {5} completes first, the source {0,1,2} last.
  EXPECT_EQ(comp[5], 0);
  EXPECT_EQ(comp[0], 2);
}

TEST(MotionGraph, TarjanIsIterativeOnALongChain) {
  const int64_t n = 300000;  // deep enough to overflow a recursive implementation's stack
  std::vector<std::pair<int64_t, int64_t>> edges;
  for (int64_t v = 0; v + 1 < n; ++v) edges.emplace_back(v, v + 1);
  edges.emplace_back(n - 1, 0);
  std::vector<int64_t> off, tgt;
  Csr(n, edges, &off, &tgt);
  int64_t count = 0;
  const auto comp = StronglyConnectedComponents(off, tgt, &count);
  EXPECT_EQ(count, 1);
  EXPECT_EQ(comp[0], comp[n - 1]);
}

ClipCut MakeCut(int from_clip, int64_t from_frame, int to_clip, int64_t to_frame, double cost) {
  ClipCut c;
  c.from_clip = from_clip;
  c.from_frame = from_frame;
  c.to_clip = to_clip;
  c.to_frame = to_frame;
  c.cost = cost;
  return c;
}

TEST(MotionGraph, PruningRemovesADeadEndClip) {
  // A <-> B both ways; A -> C but nothing leaves C: C is a dead end.
  const std::vector<ClipCut> cuts = {MakeCut(0, 40, 1, 5, 0.1), MakeCut(1, 45, 0, 2, 0.2),
                                     MakeCut(0, 30, 2, 10, 0.05)};
  const MotionGraph g = BuildMotionGraph({"A", "B", "C"}, {50, 50, 50}, cuts);
  EXPECT_EQ(g.nodes_total, 150);
  EXPECT_EQ(g.candidate_cuts, 3);
  ASSERT_EQ(g.kept.size(), 3u);
  EXPECT_TRUE(g.kept[2].empty());
  // A plays from 3 (after the cut B[45] -> A[2]) to 40; B from 6 to 45.
  ASSERT_EQ(g.kept[0].size(), 1u);
  EXPECT_EQ(g.kept[0][0], (FrameRange{3, 40}));
  ASSERT_EQ(g.kept[1].size(), 1u);
  EXPECT_EQ(g.kept[1][0], (FrameRange{6, 45}));
  EXPECT_EQ(g.nodes_kept, 38 + 40);
  ASSERT_EQ(g.cuts.size(), 2u);
  for (const ClipCut& c : g.cuts) EXPECT_NE(c.to_clip, 2);
  const auto j = nlohmann::json::parse(MotionGraphJson(g));
  EXPECT_EQ(j["removed_clips"], nlohmann::json::array({"C"}));
  EXPECT_EQ(j["clips"][0]["kept"][0], nlohmann::json::array({3, 40}));
  const std::string dot = MotionGraphDot(g);
  EXPECT_NE(dot.find("\"A\" -> \"B\""), std::string::npos);
  EXPECT_EQ(dot.find("\"A\" -> \"C\""), std::string::npos);
  EXPECT_NE(dot.find("style=dashed"), std::string::npos);
}

TEST(MotionGraph, LoopWithinOneClip) {
  const MotionGraph g = BuildMotionGraph({"walk"}, {100}, {MakeCut(0, 80, 0, 20, 0.1)});
  ASSERT_EQ(g.kept[0].size(), 1u);
  EXPECT_EQ(g.kept[0][0], (FrameRange{21, 80}));
  EXPECT_EQ(g.cuts.size(), 1u);
}

TEST(MotionGraph, NoCycleGivesAnEmptyGraph) {
  const MotionGraph g = BuildMotionGraph({"A", "B"}, {30, 30}, {MakeCut(0, 10, 1, 5, 0.1)});
  EXPECT_EQ(g.nodes_kept, 0);
  EXPECT_TRUE(g.cuts.empty());
}

TEST(MotionGraph, CutIntoALastFrameLeadsNowhere) {
  // B[29] is B's last frame: playing "B from 30" is impossible, so that cut is dropped and the
  // graph has no cycle.
  const MotionGraph g = BuildMotionGraph({"A", "B"}, {30, 30}, {MakeCut(0, 10, 1, 29, 0.1), MakeCut(1, 20, 0, 2, 0.1)});
  EXPECT_EQ(g.nodes_kept, 0);
  EXPECT_THROW(BuildMotionGraph({"A"}, {30}, {MakeCut(0, 30, 0, 2, 0.1)}), Error);
}

TEST(MotionGraph, PngIsWritten) {
  const MotionGraph g = BuildMotionGraph({"A", "B", "C"}, {50, 50, 50},
                                         {MakeCut(0, 40, 1, 5, 0.1), MakeCut(1, 45, 0, 2, 0.2), MakeCut(0, 30, 2, 10, 0.05)});
  const auto path = std::filesystem::temp_directory_path() / ("sbmpd_graph_test_" + std::to_string(::getpid()) + ".png");
  WriteMotionGraphPng(path, g);
  const std::string bytes = ReadFile(path);
  std::filesystem::remove(path);
  ASSERT_GT(bytes.size(), 1000u);
  EXPECT_EQ(bytes.substr(1, 3), "PNG");
}

}  // namespace
}  // namespace sbmpd
