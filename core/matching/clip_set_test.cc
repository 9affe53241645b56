#include "core/matching/clip_set.h"

#include <gtest/gtest.h>

#include <unistd.h>

#include <filesystem>
#include <string>

#include "core/io/atomic_file.h"
#include "core/io/error.h"
#include "core/synthetic/synthetic.h"

namespace sbmpd {
namespace {

namespace fs = std::filesystem;

class MatchClipSet : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() / ("sbmpd_clipset_" + std::to_string(::getpid()));
    fs::create_directories(dir_ / "walk");
    SkeletonSequence s;
    s.poses = MakeWalkingSkeleton(40, 5, 0.0);
    for (size_t f = 0; f < s.poses.size(); ++f) s.frame_numbers.push_back(static_cast<long long>(f) + 100);
    WriteSkeletonCsv(dir_ / "walk" / "landmarks.csv", s);
  }
  void TearDown() override { fs::remove_all(dir_); }
  fs::path Write(const std::string& json) {
    const fs::path p = dir_ / "set.json";
    WriteFileAtomic(p, json);
    return p;
  }
  std::string ErrorOf(const std::string& json, bool load = true) {
    try {
      ReadClipSet(Write(json), load);
    } catch (const Error& e) {
      return e.what();
    }
    return "";
  }
  fs::path dir_;
};

TEST_F(MatchClipSet, ReadsSkeletonsLabelsAndLayouts) {
  const ClipSet set = ReadClipSet(Write(R"({"fps": 25, "clips": [
      {"name": "w", "skeleton": "walk/landmarks.csv", "labels": {"stand": [0, 4], "walk": [[5, 20], [25, 39]]}},
      {"name": "bare", "frames": 12, "fps": 50}]})"), false);
  ASSERT_EQ(set.clips.size(), 2u);
  EXPECT_EQ(set.clips[0].frames, 40);
  EXPECT_EQ(set.clips[0].skeleton.size(), 40u);  // read to count its frames
  EXPECT_DOUBLE_EQ(set.clips[0].fps, 25.0);
  EXPECT_DOUBLE_EQ(set.clips[1].fps, 50.0);
  EXPECT_EQ(set.clips[1].frames, 12);
  ASSERT_EQ(set.clips[0].labels.at("walk").size(), 2u);
  EXPECT_EQ(set.clips[0].labels.at("walk")[1], (FrameRange{25, 39}));
  EXPECT_EQ(set.clips[0].labels.at("stand")[0], (FrameRange{0, 4}));
  EXPECT_EQ(set.Find("bare"), 1);
  EXPECT_EQ(set.Find("nope"), -1);
  EXPECT_EQ(set.TotalFrames(), 52);
}

TEST_F(MatchClipSet, ErrorsNameTheClip) {
  EXPECT_NE(ErrorOf(R"({"clips": [{"name": "w", "skeleton": "walk/landmarks.csv", "labels": {"x": [30, 40]}}]})")
                .find("clip 'w': label 'x': range [30, 40] is outside the clip's 40 frames"),
            std::string::npos);
  EXPECT_NE(ErrorOf(R"({"clips": [{"name": "w", "frames": 3}, {"name": "w", "frames": 3}]})", false).find("duplicate"),
            std::string::npos);
  EXPECT_NE(ErrorOf(R"({"clips": [{"name": "w", "skeleton": "walk/landmarks.csv", "frames": 41}]})").find("has 40"),
            std::string::npos);
  EXPECT_NE(ErrorOf(R"({"clips": [{"name": "w", "frames": 3}]})", true).find("needs \"skeleton\""), std::string::npos);
  EXPECT_NE(ErrorOf(R"({"clips": []})").find("no clips"), std::string::npos);
  EXPECT_NE(ErrorOf("[1, 2").find("not valid JSON"), std::string::npos);
  EXPECT_THROW(LoadClips({"a.csv"}, (dir_ / "set.json").string(), 30), Error);
  EXPECT_THROW(LoadClips({}, "", 30), Error);
}

// Regression (issue 12): float or out-of-range counts were converted without a check.
TEST_F(MatchClipSet, CountsAndRatesAreChecked) {
  EXPECT_NE(ErrorOf(R"({"clips": [{"name": "w", "frames": 1e300}]})", false).find("\"frames\" must be an integer"),
            std::string::npos);
  EXPECT_NE(ErrorOf(R"({"clips": [{"name": "w", "frames": 10, "labels": {"x": [0, 1e19]}}]})", false).find("label 'x'"),
            std::string::npos);
  EXPECT_NE(ErrorOf(R"({"fps": 1e308, "clips": [{"name": "w", "frames": 3}]})", false).find("\"fps\""), std::string::npos);
  // /dev/zero as a clip's skeleton: an error naming it, not an endless read.
  EXPECT_NE(ErrorOf(R"({"clips": [{"name": "w", "skeleton": "/dev/zero"}]})").find("/dev/zero"), std::string::npos);
}

// Regression (issue 12): a 100 000-frame clip ended in bad_alloc after seconds of work; the
// pair matrix is now checked against kMaxMatrixCells before anything is computed.
TEST_F(MatchClipSet, OversizedClipPairIsRefusedUpFront) {
  ClipSet set;
  Clip big;
  big.name = "long_take";
  big.frames = 100000;
  set.clips.push_back(big);
  try {
    CheckPairMatrixSize(set);
    FAIL();
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("long_take"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("limit"), std::string::npos) << e.what();
  }
  set.clips[0].frames = 20000;
  EXPECT_NO_THROW(CheckPairMatrixSize(set));
}

TEST(MatchClipLayout, FirstNodesAreOverflowChecked) {
  EXPECT_EQ(ClipFirstNodes({3, 4}), (std::vector<int64_t>{0, 3, 7}));
  EXPECT_THROW(ClipFirstNodes({INT64_MAX, 1}), Error);
  EXPECT_THROW(ClipFirstNodes({-1}), Error);
}
}  // namespace
}  // namespace sbmpd
