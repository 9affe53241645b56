#include "core/keypoints/openpose_json.h"

#include <gtest/gtest.h>

#include "core/io/error.h"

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

}  // namespace
}  // namespace sbmpd
