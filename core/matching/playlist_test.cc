#include "core/matching/playlist.h"

#include <gtest/gtest.h>

#include <sstream>

#include <nlohmann/json.hpp>

#include "core/io/error.h"

namespace sbmpd {
namespace {

Playlist Sample() {
  Playlist p;
  p.fps = 30;
  p.blend_margin_frames = 4;
  p.script = "a -> b(>=1s) -> a";
  p.clips = {{"a", 100}, {"b", 50}, {"unused", 30}};
  PlaylistEntry e1;
  e1.step = "a";
  e1.clip = "a";
  e1.first = 10;
  e1.last = 19;
  e1.blend_out = 4;
  PlaylistEntry e2;
  e2.step = "b";
  e2.clip = "b";
  e2.first = 5;
  e2.last = 9;
  e2.transition = "cut";
  e2.cut_from = 19;
  e2.cut_to = 4;
  e2.cut_cost = 0.1234567890123456789;
  e2.blend_in = 4;
  e2.blend_out = 4;
  PlaylistEntry e3;
  e3.step = "a";
  e3.clip = "a";
  e3.first = 15;
  e3.last = 30;
  e3.transition = "cut";
  e3.cut_from = 9;
  e3.cut_to = 14;
  e3.cut_cost = 1.0 / 3.0;
  e3.blend_in = 4;
  p.entries = {e1, e2, e3};
  return p;
}

TEST(MatchPlaylist, JsonRoundTrip) {
  const Playlist p = Sample();
  const std::string text = PlaylistJson(p);
  const Playlist back = ParsePlaylistJson(text, "test");
  EXPECT_TRUE(back == p);
  EXPECT_EQ(back.entries[1].cut_cost, p.entries[1].cut_cost);  // bit-exact
  EXPECT_EQ(PlaylistJson(back), text);
  const auto j = nlohmann::json::parse(text);
  EXPECT_EQ(j["total_frames"], 10 + 5 + 16);
  EXPECT_EQ(j["cuts"], 2);
  EXPECT_EQ(j["entries"][2]["record_in"], 15);
}

TEST(MatchPlaylist, RejectsMalformed) {
  EXPECT_THROW(ParsePlaylistJson("{\"format\": \"other\"}", "x"), Error);
  EXPECT_THROW(ParsePlaylistJson("not json", "x"), Error);
  std::string text = PlaylistJson(Sample());
  text.replace(text.find("\"cut\""), 5, "\"jump\"");  // an unknown transition
  EXPECT_THROW(ParsePlaylistJson(text, "x"), Error);
}

TEST(MatchPlaylist, CsvHasOneRowPerEntryOnTheTimeline) {
  const std::string csv = PlaylistCsv(Sample());
  std::istringstream in(csv);
  std::vector<std::string> lines;
  for (std::string l; std::getline(in, l);) lines.push_back(l);
  ASSERT_EQ(lines.size(), 4u);
  EXPECT_EQ(lines[0].rfind("event,step,clip,first,last,frames,record_in,record_out,transition", 0), 0u);
  EXPECT_EQ(lines[1].rfind("1,a,a,10,19,10,0,9,start,,,,0,4", 0), 0u) << lines[1];
  EXPECT_EQ(lines[2].rfind("2,b,b,5,9,5,10,14,cut,19,4,0.1234567890123456", 0), 0u) << lines[2];
}

TEST(MatchMeshingCost, UnionOfRangesPlusBlendMargins) {
  const MeshingCost m = ComputeMeshingCost(Sample(), 2.5);
  EXPECT_EQ(m.captured_frames, 180);
  // a: [10, 19 + 4] and [15 - 4, 30] merge into [10, 30] (21); b: [5 - 4, 9 + 4] = [1, 13] (13).
  ASSERT_EQ(m.clips.size(), 3u);
  ASSERT_EQ(m.clips[0].ranges.size(), 1u);
  EXPECT_EQ(m.clips[0].ranges[0], (FrameRange{10, 30}));
  EXPECT_EQ(m.clips[0].meshed, 21);
  EXPECT_EQ(m.clips[1].ranges[0], (FrameRange{1, 13}));
  EXPECT_EQ(m.clips[1].meshed, 13);
  EXPECT_EQ(m.clips[2].meshed, 0);
  EXPECT_EQ(m.meshed_frames, 34);
  EXPECT_EQ(m.output_frames, 31);
  EXPECT_DOUBLE_EQ(m.captured_cost, 450.0);
  EXPECT_DOUBLE_EQ(m.meshed_cost, 85.0);
  EXPECT_DOUBLE_EQ(m.ratio, 180.0 / 34.0);
  const auto j = nlohmann::json::parse(MeshingCostJson(m));
  EXPECT_EQ(j["meshed_frames"], 34);
}

TEST(MatchMeshingCost, MarginsClampToTheClipAndDisjointRangesAdd) {
  Playlist p;
  p.clips = {{"a", 20}};
  PlaylistEntry e;
  e.clip = "a";
  e.first = 1;
  e.last = 3;
  e.blend_in = 5;  // clamps at frame 0
  PlaylistEntry f = e;
  f.first = 15;
  f.last = 18;
  f.blend_in = 0;
  f.blend_out = 5;  // clamps at frame 19
  p.entries = {e, f};
  const MeshingCost m = ComputeMeshingCost(p, 1.0);
  ASSERT_EQ(m.clips[0].ranges.size(), 2u);
  EXPECT_EQ(m.meshed_frames, 4 + 5);
  EXPECT_DOUBLE_EQ(m.ratio, 20.0 / 9.0);
  p.entries[1].clip = "missing";
  EXPECT_THROW(ComputeMeshingCost(p, 1.0), Error);
  p.entries[1].clip = "a";
  p.entries[1].last = 20;
  EXPECT_THROW(ComputeMeshingCost(p, 1.0), Error);
}

// Regression (issue 12): a huge blend_out overflowed last + blend_out and `sbmpd cost` printed a
// negative frame count; now every count is an integer within kMaxFrames, or an error.
TEST(MatchPlaylist, CountsOutOfRangeAreErrors) {
  const std::string good = PlaylistJson(Sample());
  auto with = [&](const std::string& from, const std::string& to) {
    std::string t = good;
    const size_t at = t.find(from);
    EXPECT_NE(at, std::string::npos) << from;
    return t.replace(at, from.size(), to);
  };
  for (const std::string bad : {with("\"blend_out\": 4", "\"blend_out\": 9223372036854775807"),
                                with("\"blend_out\": 4", "\"blend_out\": 1e300"),
                                with("\"blend_in\": 0", "\"blend_in\": -5"),
                                with("\"first\": 10", "\"first\": 10.5"),
                                with("\"frames\": 100", "\"frames\": 1e19"),
                                with("\"fps\": 30", "\"fps\": 1e308")}) {
    try {
      ParsePlaylistJson(bad, "p.json");
      ADD_FAILURE() << bad;
    } catch (const Error& e) {
      EXPECT_NE(std::string(e.what()).find("p.json: "), std::string::npos) << e.what();
    }
  }
  // The largest allowed margins still give a non-negative, clamped meshing cost.
  const Playlist p = ParsePlaylistJson(with("\"blend_out\": 4", "\"blend_out\": 2147483647"), "p.json");
  const MeshingCost m = ComputeMeshingCost(p, 1.0);
  EXPECT_GE(m.meshed_frames, 0);
  EXPECT_LE(m.meshed_frames, m.captured_frames);
}

// Regression (issue 12): a non-UTF-8 script or clip name made PlaylistJson throw type_error.316.
TEST(MatchPlaylist, JsonOfNonUtf8NamesIsWritten) {
  Playlist p = Sample();
  p.script = "walk\xff -> stop";
  p.clips[0].name = p.entries[0].clip = "a\xfe";
  EXPECT_NO_THROW(nlohmann::json::parse(PlaylistJson(p)));
}
}  // namespace
}  // namespace sbmpd
