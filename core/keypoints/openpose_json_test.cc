#include "core/keypoints/openpose_json.h"

#include <gtest/gtest.h>

#include <filesystem>

#include "core/camera/calibration.h"
#include "core/io/atomic_file.h"
#include "core/io/error.h"
#include "core/keypoints/keypoint_folder.h"
#include "core/synthetic/synthetic.h"
#include "core/io/test_dirs.h"

namespace sbmpd {
namespace {

std::string Person(double conf, int values = 75) {
  std::string s = "{\"person_id\":[-1],\"pose_keypoints_2d\":[";
  for (int i = 0; i < values; ++i) {
    if (i) s += ",";
    s += (i % 3 == 2) ? std::to_string(conf) : std::to_string(100 + i);
  }
  return s + "]}";
}

TEST(OpenPoseJson, ParsesPeopleAndOldKey) {
  const std::string doc = "{\"version\":1.3,\"people\":[" + Person(0.5) + "," + Person(0.8) + "]}";
  auto people = ParseOpenPoseJson(doc, "x.json");
  ASSERT_EQ(people.size(), 2u);
  EXPECT_DOUBLE_EQ(people[0][1].pixel.x(), 103);
  EXPECT_DOUBLE_EQ(people[0][1].pixel.y(), 104);
  EXPECT_EQ(MostConfidentPerson(people), 1);
  std::string old = "{\"version\":1.0,\"people\":[{\"pose_keypoints\":[";
  for (int i = 0; i < 75; ++i) old += std::string(i ? "," : "") + "1";
  old += "]}]}";
  EXPECT_EQ(ParseOpenPoseJson(old, "old.json").size(), 1u);
}

TEST(OpenPoseJson, SkipsEmptyEntriesAndAcceptsNoPeople) {
  EXPECT_TRUE(ParseOpenPoseJson("{\"version\":1.3,\"people\":[]}", "e.json").empty());
  const auto p = ParseOpenPoseJson("{\"people\":[{}, {\"pose_keypoints_2d\":[]}, " + Person(0.9) + "]}", "e.json");
  EXPECT_EQ(p.size(), 1u);
  EXPECT_EQ(MostConfidentPerson({}), -1);
}

TEST(OpenPoseJson, MalformedDocumentsNameTheSource) {
  auto expect_error = [](const std::string& doc, const std::string& needle) {
    try {
      ParseOpenPoseJson(doc, "cam3/f_000000000007_keypoints.json");
      ADD_FAILURE() << doc.substr(0, 60);
    } catch (const Error& e) {
      const std::string msg = e.what();
      EXPECT_EQ(msg.rfind("cam3/f_000000000007_keypoints.json: ", 0), 0u) << msg;
      EXPECT_NE(msg.find(needle), std::string::npos) << msg;
    }
  };
  const std::string full = "{\"people\":[" + Person(0.9) + "]}";
  expect_error(full.substr(0, full.size() / 2), "invalid JSON");
  expect_error("{\"people\":[" + Person(0.9, 54) + "]}", "54 keypoint values, expected 75");
  std::string with_nan = full;
  with_nan.replace(with_nan.find("100"), 3, "NaN");
  expect_error(with_nan, "invalid JSON");
  expect_error("{\"version\":1.3}", "no \"people\"");
  std::string neg = full;
  neg.replace(neg.find("0.900000"), 8, "-1.00000");
  expect_error(neg, "invalid confidence");
}

TEST(OpenPoseJson, EncodeParseRoundTrip) {
  PersonKeypoints p(25);
  for (int j = 0; j < 25; ++j) p[static_cast<size_t>(j)] = {Eigen::Vector2d(10.25 * j, 3.5 * j), j % 2 ? 0.75 : 0.0};
  const auto back = ParseOpenPoseJson(EncodeOpenPoseJson({p}), "rt.json");
  ASSERT_EQ(back.size(), 1u);
  for (int j = 0; j < 25; ++j) {
    EXPECT_DOUBLE_EQ(back[0][static_cast<size_t>(j)].pixel.x(), 10.25 * j);
    EXPECT_DOUBLE_EQ(back[0][static_cast<size_t>(j)].confidence, j % 2 ? 0.75 : 0.0);
  }
}

TEST(OpenPoseJson, FrameNumbersFromNames) {
  EXPECT_EQ(FrameNumberFromFileName("cam_01_000000000042_keypoints.json"), 42);
  EXPECT_EQ(FrameNumberFromFileName("Static_cam_01.00005.json"), 5);
  EXPECT_EQ(FrameNumberFromFileName("walk.0012.json"), 12);
  EXPECT_EQ(FrameNumberFromFileName("frame7_keypoints.json"), 7);
  EXPECT_EQ(FrameNumberFromFileName("nodigits.json"), -1);
}

TEST(KeypointFolder, NaturalFrameOrderAndMissingFolders) {
  const auto dir = FreshTestDir("kp_natural");
  const auto cams = MakeStudioRig(false, 3);
  std::filesystem::create_directories(dir / cams[0].name);
  std::filesystem::create_directories(dir / cams[1].name);
  const std::string doc = "{\"people\":[" + Person(0.9) + "]}";
  for (const char* f : {"x_9.json", "x_10.json", "x_100.json", "x_2.json"}) WriteFileAtomic(dir / cams[0].name / f, doc);
  WriteFileAtomic(dir / cams[1].name / "y_0010.json", doc);
  const KeypointFolder k = ScanKeypointFolder(dir, cams);
  EXPECT_EQ(k.frame_numbers, (std::vector<long long>{2, 9, 10, 100}));
  ASSERT_EQ(k.cameras_without_folder.size(), 1u);
  EXPECT_EQ(k.cameras_without_folder[0], cams[2].name);
  const auto det = LoadFrameDetections(k, cams.size(), 2);  // frame 10: both cameras
  EXPECT_EQ(det[0].size(), 25u);
  EXPECT_EQ(det[1].size(), 25u);
  EXPECT_TRUE(det[2].empty());
  EXPECT_TRUE(LoadFrameDetections(k, cams.size(), 0)[1].empty());  // frame 2: camera 1 has no file
}

TEST(KeypointFolder, BadLayoutsAreErrors) {
  const auto cams = MakeStudioRig(false, 2);
  auto expect_error = [&](const std::filesystem::path& dir, const std::string& needle) {
    try {
      ScanKeypointFolder(dir, cams);
      ADD_FAILURE() << dir;
    } catch (const Error& e) {
      EXPECT_NE(std::string(e.what()).find(needle), std::string::npos) << e.what();
    }
  };
  expect_error(FreshTestDir("kp_none") / "missing", "does not exist");
  expect_error(FreshTestDir("kp_empty"), "no camera subfolders");
  const auto stray = FreshTestDir("kp_stray");
  std::filesystem::create_directories(stray / "cam_99");
  expect_error(stray, "no camera named 'cam_99'");
  const auto nojson = FreshTestDir("kp_nojson");
  std::filesystem::create_directories(nojson / cams[0].name);
  expect_error(nojson, "holds no .json");
  const auto dup = FreshTestDir("kp_dup");
  std::filesystem::create_directories(dup / cams[0].name);
  WriteFileAtomic(dup / cams[0].name / "a_1.json", "{}");
  WriteFileAtomic(dup / cams[0].name / "b_001.json", "{}");
  expect_error(dup, "frame number 1 also used");
}

}  // namespace
}  // namespace sbmpd
