#include "core/keypoints/keypoint_model.h"

#include <gtest/gtest.h>

#include <filesystem>
#include <unistd.h>

#include "core/io/atomic_file.h"
#include "core/io/error.h"
#include "core/io/test_dirs.h"

namespace sbmpd {
namespace {

std::filesystem::path ModelsFileInSource() {
  return SourceDir() / "core" / "keypoints" / "models" / "keypoint_models.json";
}

TEST(KeypointModel, BuiltInModelsAreTheSourceFile) {
  // The library carries the source tree's file byte for byte (generated at build time).
  const auto file = ModelsFileInSource();
  if (!std::filesystem::exists(file)) GTEST_SKIP() << file << " not found (built from another tree)";
  EXPECT_EQ(ReadFile(file), std::string(EmbeddedKeypointModelsJson()));
  const auto models = ParseKeypointModels(EmbeddedKeypointModelsJson(), "embedded");
  EXPECT_TRUE(models.count("body25") && models.count("body25b"));
}

TEST(KeypointModel, Body25IsIdentity) {
  const auto models = ParseKeypointModels(EmbeddedKeypointModelsJson(), "embedded");
  const KeypointModel& m = models.at("body25");
  EXPECT_TRUE(m.identity);
  EXPECT_EQ(m.num_keypoints(), 25);
  PersonKeypoints p(25);
  for (int i = 0; i < 25; ++i) p[static_cast<size_t>(i)] = {Eigen::Vector2d(i, 2 * i), 0.5};
  const auto q = MapToBody25(m, p);
  for (int i = 0; i < 25; ++i) EXPECT_EQ(q[static_cast<size_t>(i)].pixel, p[static_cast<size_t>(i)].pixel);
}

TEST(KeypointModel, Body25bMapsToBody25WithMidHipFromTheHips) {
  const KeypointModel m = ParseKeypointModels(EmbeddedKeypointModelsJson(), "embedded").at("body25b");
  EXPECT_FALSE(m.identity);
  // Pixel of source keypoint i = (10 i, 1000 + i), confidence 0.5 + i / 100.
  PersonKeypoints p(25);
  for (int i = 0; i < 25; ++i) p[static_cast<size_t>(i)] = {Eigen::Vector2d(10.0 * i, 1000.0 + i), 0.5 + i / 100.0};
  const PersonKeypoints q = MapToBody25(m, p);
  ASSERT_EQ(q.size(), 25u);
  // The README's map (BODY_25 index: BODY_25B source).
  const std::vector<std::pair<int, int>> map = {{0, 0},   {1, 17},  {2, 6},   {3, 8},   {4, 10},  {5, 5},   {6, 7},
                                                {7, 9},   {9, 12},  {10, 14}, {11, 16}, {12, 11}, {13, 13}, {14, 15},
                                                {15, 2},  {16, 1},  {17, 4},  {18, 3},  {19, 19}, {20, 20}, {21, 21},
                                                {22, 22}, {23, 23}, {24, 24}};
  for (const auto& [dst, src] : map) {
    EXPECT_EQ(q[static_cast<size_t>(dst)].pixel, p[static_cast<size_t>(src)].pixel) << dst;
    EXPECT_DOUBLE_EQ(q[static_cast<size_t>(dst)].confidence, p[static_cast<size_t>(src)].confidence) << dst;
  }
  EXPECT_DOUBLE_EQ(q[8].pixel.x(), 0.5 * (110 + 120));
  EXPECT_DOUBLE_EQ(q[8].pixel.y(), 0.5 * (1011 + 1012));
  EXPECT_DOUBLE_EQ(q[8].confidence, 0.61);  // the smaller of the hips'
  p[12].confidence = 0;                      // RHip undetected: MidHip absent too
  EXPECT_EQ(MapToBody25(m, p)[8].confidence, 0.0);
}

TEST(KeypointModel, AModelAddedAsDataNeedsNoCode) {
  const auto dir = std::filesystem::temp_directory_path() / ("sbmpd_model_test_" + std::to_string(::getpid()));
  std::filesystem::create_directories(dir);
  const auto file = dir / "models.json";
  WriteFileAtomic(file, R"({"models": {"tiny3": {"keypoints": ["A", "LHip", "RHip"],
                          "to_body25": {"Nose": ["A"], "LHip": ["LHip"], "RHip": ["RHip"], "MidHip": ["LHip", "RHip"]}}}})");
  const KeypointModel m = LoadKeypointModel("tiny3", file);
  EXPECT_EQ(m.num_keypoints(), 3);
  const PersonKeypoints q = MapToBody25(m, {{Eigen::Vector2d(1, 2), 0.9}, {Eigen::Vector2d(4, 4), 0.8}, {Eigen::Vector2d(6, 8), 0.7}});
  EXPECT_EQ(q[0].pixel, Eigen::Vector2d(1, 2));
  EXPECT_EQ(q[8].pixel, Eigen::Vector2d(5, 6));
  EXPECT_EQ(q[1].confidence, 0.0);  // Neck: not in this model
  try {
    LoadKeypointModel("coco17", file);
    ADD_FAILURE();
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("no keypoint model 'coco17' (known: tiny3)"), std::string::npos) << e.what();
    EXPECT_EQ(std::string(e.what()).rfind(file.string(), 0), 0u) << e.what();
  }
  std::filesystem::remove_all(dir);
}

TEST(KeypointModel, MalformedModelsAreErrors) {
  auto expect_error = [](const std::string& doc, const std::string& needle) {
    try {
      ParseKeypointModels(doc, "m.json");
      ADD_FAILURE() << doc;
    } catch (const Error& e) {
      EXPECT_NE(std::string(e.what()).find(needle), std::string::npos) << e.what();
      EXPECT_EQ(std::string(e.what()).rfind("m.json: ", 0), 0u) << e.what();
    }
  };
  expect_error("{\"models\": {", "invalid JSON");
  expect_error("{}", "no \"models\"");
  expect_error(R"({"models": {"x": {"keypoints": []}}})", "non-empty \"keypoints\"");
  expect_error(R"({"models": {"x": {"keypoints": ["A"], "to_body25": {"Chin": ["A"]}}}})", "'Chin' is not a BODY_25 joint");
  expect_error(R"({"models": {"x": {"keypoints": ["A"], "to_body25": {"Nose": ["B"]}}}})", "is not one of the model's keypoints");
  expect_error(R"({"models": {"x": {"keypoints": ["A", "A"], "to_body25": {}}}})", "listed twice");
}

}  // namespace
}  // namespace sbmpd
