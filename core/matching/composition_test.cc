#include "core/matching/composition.h"

#include <gtest/gtest.h>

#include <cmath>
#include <map>

#include "core/io/error.h"
#include "core/io/limits.h"
#include "core/matching/loops.h"
#include "core/matching/test_clips.h"
#include "core/synthetic/synthetic.h"

namespace sbmpd {
namespace {

ClipCut MakeCut(int from_clip, int64_t from_frame, int to_clip, int64_t to_frame, double cost) {
  ClipCut c;
  c.from_clip = from_clip;
  c.from_frame = from_frame;
  c.to_clip = to_clip;
  c.to_frame = to_frame;
  c.cost = c.distance_m = cost;
  return c;
}

// One clip of 100 frames at 10 fps: start [0, 29], walk [30, 69], stop [70, 99].
std::map<std::string, int64_t> FramesPerStep(const Playlist& p) {
  std::map<std::string, int64_t> n;
  for (const auto& e : p.entries) n[e.step] += e.frames();
  return n;
}

// Every entry stays inside its clip, cuts join the previous entry's end to this entry's start,
// continues are natural successors.
void ExpectConsistent(const Playlist& p, const ClipSet& set) {
  ASSERT_FALSE(p.entries.empty());
  EXPECT_EQ(p.entries.front().transition, "start");
  for (size_t k = 0; k < p.entries.size(); ++k) {
    const auto& e = p.entries[k];
    const int c = set.Find(e.clip);
    ASSERT_GE(c, 0);
    EXPECT_GE(e.first, 0);
    EXPECT_LT(e.last, set.clips[c].frames);
    if (k == 0) continue;
    const auto& prev = p.entries[k - 1];
    if (e.transition == "cut") {
      EXPECT_EQ(e.cut_from, prev.last);
      EXPECT_EQ(e.cut_to + 1, e.first);
    } else {
      EXPECT_EQ(e.transition, "continue");
      EXPECT_EQ(e.clip, prev.clip);
      EXPECT_EQ(e.first, prev.last + 1);
    }
  }
}

TEST(MatchCompose, ParseScript) {
  const auto s = ParseScript("start_walk -> walk(>=10s) -> idle(2s..4s) -> turn(<=90f)\n# comment\n -> stop");
  ASSERT_EQ(s.size(), 5u);
  EXPECT_EQ(s[0].name, "start_walk");
  EXPECT_FALSE(s[0].min.set());
  EXPECT_DOUBLE_EQ(s[1].min.value, 10.0);
  EXPECT_FALSE(s[1].min.in_frames);
  EXPECT_DOUBLE_EQ(s[2].min.value, 2.0);
  EXPECT_DOUBLE_EQ(s[2].max.value, 4.0);
  EXPECT_TRUE(s[3].max.in_frames);
  EXPECT_DOUBLE_EQ(s[3].max.value, 90.0);
  EXPECT_EQ(s[4].name, "stop");
  const auto j = ParseScript(R"({"steps": [{"name": "walk", "min_s": 3}, {"name": "stop", "max_frames": 40}]})");
  ASSERT_EQ(j.size(), 2u);
  EXPECT_DOUBLE_EQ(j[0].min.value, 3.0);
  EXPECT_TRUE(j[1].max.in_frames);
  try {
    ParseScript("a -> walk(>=ten) -> b");
    FAIL();
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("step 2 'walk(>=ten)'"), std::string::npos) << e.what();
  }
  EXPECT_THROW(ParseScript("a -> -> b"), Error);
  EXPECT_THROW(ParseScript(""), Error);
}

TEST(MatchCompose, RespectsDurationsWithLoops) {
  const ClipSet set = StartWalkStop();
  // A walk loop: play up to 65, then from 35 again (31 frames repeat), and a dearer one.
  const std::vector<ClipCut> cuts = {MakeCut(0, 65, 0, 34, 0.1), MakeCut(0, 60, 0, 40, 0.25)};
  const std::string text = "start -> walk(>=10s) -> stop";
  const Playlist p = Compose(set, cuts, ParseScript(text), {}, text);
  ExpectConsistent(p, set);
  const auto per_step = FramesPerStep(p);
  EXPECT_GE(per_step.at("walk"), 100);  // 10 s at 10 fps
  EXPECT_EQ(per_step.at("start"), 30);  // starts at the start of its range...
  EXPECT_EQ(per_step.at("stop"), 30);   // ...and plays the stop to its end
  EXPECT_EQ(p.entries.front().first, 0);
  EXPECT_EQ(p.entries.back().last, 99);
  // 40 walk frames + 31 per loop: two loops reach 102 >= 100, one (71) does not.
  EXPECT_EQ(p.Cuts(), 2);
  EXPECT_NEAR(p.TotalCutCost(), 0.2, 1e-12);
  for (const auto& e : p.entries)
    if (e.transition == "cut") {
      EXPECT_EQ(e.cut_from, 65);
      EXPECT_EQ(e.cut_to, 34);
      EXPECT_EQ(e.blend_in, 4);
    }
  EXPECT_EQ(p.script, text);
  // Without a duration the walk just plays through, no cut.
  const Playlist plain = Compose(set, cuts, ParseScript("start -> walk -> stop"), {});
  EXPECT_EQ(plain.Cuts(), 0);
  EXPECT_EQ(plain.TotalFrames(), 100);
}

TEST(MatchCompose, ReportsTheStepThatFails) {
  const ClipSet set = StartWalkStop();
  auto message = [&](const std::string& script, const std::vector<ClipCut>& cuts) -> std::string {
    try {
      Compose(set, cuts, ParseScript(script), {});
    } catch (const Error& e) {
      return e.what();
    }
    return "";
  };
  // No loop: the walk cannot last 10 s.
  std::string m = message("start -> walk(>=10s) -> stop", {});
  EXPECT_NE(m.find("step 2 'walk(>=10s)'"), std::string::npos) << m;
  EXPECT_NE(m.find("longest run reached is 40 frames"), std::string::npos) << m;
  // Unknown name.
  m = message("start -> wlak -> stop", {});
  EXPECT_NE(m.find("step 2 'wlak': no clip or label"), std::string::npos) << m;
  // Nothing leads from the stop back to the start.
  m = message("stop -> start", {});
  EXPECT_NE(m.find("step 2 'start': cannot be entered from step 1 'stop'"), std::string::npos) << m;
  // The walk range is 40 frames: it cannot end within 2 s.
  m = message("walk(<=2s)", {});
  EXPECT_NE(m.find("step 1 'walk(<=2s)': cannot reach the last frame"), std::string::npos) << m;
  m = message("walk(3s..2s)", {});
  EXPECT_NE(m.find("below the lower bound"), std::string::npos) << m;
}

TEST(MatchCompose, CutsBetweenClipsAndBlendMargins) {
  ClipSet set;
  for (const char* name : {"a", "b"}) {
    Clip c;
    c.name = name;
    c.frames = 50;
    set.clips.push_back(c);
  }
  // a -> b at a[47] -> b[1]: a's blend_out is clamped to the 2 frames left, b's blend_in to 2.
  const std::vector<ClipCut> cuts = {MakeCut(0, 47, 1, 1, 0.05), MakeCut(0, 20, 1, 30, 0.01)};
  const Playlist p = Compose(set, cuts, ParseScript("a -> b"), {});
  ExpectConsistent(p, set);
  ASSERT_EQ(p.entries.size(), 2u);
  // The cheaper cut wins: a[0..20], then b from 31 to its end.
  EXPECT_EQ(p.entries[0].last, 20);
  EXPECT_EQ(p.entries[1].first, 31);
  EXPECT_EQ(p.entries[0].blend_out, 4);
  EXPECT_EQ(p.entries[1].blend_in, 4);
  ComposeOptions o;
  o.blend_margin_frames = 40;
  const Playlist wide = Compose(set, cuts, ParseScript("a -> b"), o);
  EXPECT_EQ(wide.entries[0].blend_out, 29);  // a has frames 21..49 after the cut
  EXPECT_EQ(wide.entries[1].blend_in, 31);   // b has frames 0..30 before it
  // Different frame rates are refused.
  set.clips[1].fps = 25;
  EXPECT_THROW(Compose(set, cuts, ParseScript("a -> b"), {}), Error);
}

TEST(MatchCompose, WalkLongerThanItsClipFromRealCuts) {
  // A synthetic walk of 4 s at 30 fps composed into 8 s of walking: only loops can do it.
  Clip clip;
  clip.name = "walk";
  clip.skeleton.poses = MakeWalkingSkeleton(120, 0, 0.3);
  clip.frames = 120;
  ClipSet set;
  set.clips.push_back(clip);
  const auto found = FindCutsBetweenClips({&set.clips[0].skeleton.poses}, {});
  ASSERT_FALSE(found.cuts.empty());
  const Playlist p = Compose(set, found.cuts, ParseScript("walk(>=8s)"), {});
  ExpectConsistent(p, set);
  EXPECT_GE(p.TotalFrames(), 240);
  EXPECT_GE(p.Cuts(), 1);
  for (const auto& e : p.entries) {
    if (e.transition != "cut") continue;
    bool listed = false;
    for (const ClipCut& c : found.cuts)
      listed = listed || (c.from_frame == e.cut_from && c.to_frame == e.cut_to && c.cost == e.cut_cost);
    EXPECT_TRUE(listed) << e.cut_from << " -> " << e.cut_to;
    EXPECT_LT(e.cut_cost, 0.3);
  }
  // The loops of that clip are backward cuts of acceptable length, cheapest first.
  LoopOptions lo;
  lo.min_frames = 15;
  lo.max_frames = 90;
  lo.top = 0;
  const auto loops = FindLoops(found.cuts, 0, lo);
  ASSERT_FALSE(loops.empty());
  for (size_t k = 0; k < loops.size(); ++k) {
    EXPECT_GE(loops[k].length(), 15);
    EXPECT_LE(loops[k].length(), 90);
    if (k > 0) EXPECT_LE(loops[k - 1].cost, loops[k].cost);
  }
}

TEST(MatchLoops, FiltersDirectionClipAndLength) {
  const std::vector<ClipCut> cuts = {MakeCut(0, 80, 0, 20, 0.2),  // loop 21..80 (60 frames)
                                     MakeCut(0, 50, 0, 40, 0.1),  // loop 41..50 (10 frames)
                                     MakeCut(0, 20, 0, 80, 0.0),  // forward: a skip, not a loop
                                     MakeCut(1, 80, 1, 20, 0.0),  // another clip
                                     MakeCut(0, 60, 1, 20, 0.0),  // between clips
                                     MakeCut(0, 90, 0, 39, 0.15)};  // loop 40..90 (51 frames)
  LoopOptions o;
  o.min_frames = 30;
  o.top = 0;
  auto loops = FindLoops(cuts, 0, o);
  ASSERT_EQ(loops.size(), 2u);
  EXPECT_EQ(loops[0].first, 40);
  EXPECT_EQ(loops[0].last, 90);
  EXPECT_EQ(loops[0].length(), 51);
  EXPECT_EQ(loops[1].first, 21);
  o.max_frames = 55;
  EXPECT_EQ(FindLoops(cuts, 0, o).size(), 1u);
  o.min_frames = 1;
  o.max_frames = -1;
  o.top = 2;
  loops = FindLoops(cuts, 0, o);
  ASSERT_EQ(loops.size(), 2u);
  EXPECT_DOUBLE_EQ(loops[0].cost, 0.1);
}

// Regression (issue 12): a long step overflowed std::regex's recursion (SIGSEGV in release).
TEST(MatchScript, LongStepsAreAnErrorOrParsedWithoutRegex) {
  const std::string long_name(3000, 'a');
  ASSERT_EQ(ParseScript(long_name + "(>=1s)").at(0).name, long_name);
  const std::string huge = "walk(" + std::string(100000, ' ') + ">=1s)";
  try {
    ParseScript(huge);
    FAIL();
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("longer than"), std::string::npos) << e.what();
    EXPECT_LT(std::string(e.what()).size(), 400u);
  }
  // Digits that overflow a double were std::out_of_range from std::stod (exit 3).
  EXPECT_THROW(ParseScript("walk(>=" + std::string(400, '9') + "s)"), Error);
  EXPECT_EQ(ParseScript("walk( >= 2.5 s , <= 90f )").at(0).max.value, 90);
  EXPECT_THROW(ParseScript("walk(>=1s"), Error);
  EXPECT_THROW(ParseScript("walk (x"), Error);
  EXPECT_THROW(ParseScript("(>=1s)"), Error);
  EXPECT_THROW(ParseScript("walk(>=.s)"), Error);
  // A message quotes the step printable: no raw newline or escape byte.
  try {
    ParseScript("walk(>=\x1b[2J)");
    FAIL();
  } catch (const Error& e) {
    EXPECT_EQ(std::string(e.what()).find('\x1b'), std::string::npos) << e.what();
  }
}

// Regression (issue 12): {"min_frames": 1e300} overflowed int64 when converted and was ignored.
TEST(MatchCompose, HugeBoundsAreRefusedNotIgnored) {
  const ClipSet set = StartWalkStop();
  const std::vector<ClipCut> cuts = {MakeCut(0, 65, 0, 34, 0.1)};
  for (const std::string script : {std::string(R"({"steps": [{"name": "start"}, {"name": "walk", "min_frames": 1e300}, {"name": "stop"}]})"),
                                   std::string(R"({"steps": [{"name": "start"}, {"name": "walk", "min_s": 1e300}, {"name": "stop"}]})")}) {
    try {
      Compose(set, cuts, ParseScript(script), {});
      FAIL() << script;
    } catch (const Error& e) {
      EXPECT_NE(std::string(e.what()).find("step 2 'walk'"), std::string::npos) << e.what();
      EXPECT_NE(std::string(e.what()).find("limit"), std::string::npos) << e.what();
    }
  }
  // A huge upper bound saturates (no wrapped, negative count) and meets the search-size guard.
  try {
    Compose(set, cuts, ParseScript(R"({"steps": [{"name": "start"}, {"name": "walk", "max_s": 1e300, "min_s": 1}, {"name": "stop"}]})"), {});
    FAIL();
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("2147483647 durations"), std::string::npos) << e.what();
  }
  EXPECT_THROW(ParseScript(R"({"steps": [{"name": "walk", "min_s": -1}]})"), Error);
}
// Regression (issue 12): loops --min-length 1e300 converted 1e300 * fps to int64 (undefined;
// it came out negative, so every loop passed and 0.2 s loops were returned).
TEST(MatchLoops, HugeLengthsSaturateInsteadOfWrapping) {
  const std::vector<ClipCut> cuts = {MakeCut(0, 40, 0, 33, 0.1)};
  const LoopOptions huge = LoopOptionsFromSeconds(1e300, -1, 30, 5);
  EXPECT_EQ(huge.min_frames, kMaxFrames);
  EXPECT_TRUE(FindLoops(cuts, 0, huge).empty());
  const LoopOptions normal = LoopOptionsFromSeconds(0.2, 1e300, 30, 5);
  EXPECT_EQ(normal.min_frames, 6);
  EXPECT_EQ(normal.max_frames, kMaxFrames);
  EXPECT_EQ(FindLoops(cuts, 0, normal).size(), 1u);
  EXPECT_THROW(LoopOptionsFromSeconds(std::nan(""), -1, 30, 5), Error);
  EXPECT_THROW(LoopOptionsFromSeconds(1, -1, 0, 5), Error);
}
}  // namespace
}  // namespace sbmpd
