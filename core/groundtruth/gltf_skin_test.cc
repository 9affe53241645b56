#include "core/groundtruth/gltf_skin.h"

#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>

#include <Eigen/Core>
#include <gtest/gtest.h>
#include <unistd.h>

#include "core/groundtruth/test_glb.h"
#include "core/io/error.h"

namespace sbmpd {
namespace {

namespace fs = std::filesystem;

TEST(TgtGltf, EvaluatesSkinAtFrameTimesInZUp) {
  const fs::path dir = fs::temp_directory_path() / ("sbmpd_gltf_" + std::to_string(::getpid()));
  fs::create_directories(dir);
  ASSERT_TRUE(WriteTwoBoneGlb(dir / "avatar.glb"));
  GltfSkinInfo info;
  const VertexSequence v = ReadVerticesGltf(dir / "avatar.glb", 4.0, -1, -1, &info);
  EXPECT_EQ(info.joints, 2);
  EXPECT_EQ(info.vertices, 3);
  EXPECT_DOUBLE_EQ(info.animation_seconds, 1.0);
  ASSERT_EQ(v.frames, 5);  // t = 0, 0.25, ..., 1
  ASSERT_EQ(v.vertices, 3);
  for (int64_t f = 0; f < v.frames; ++f) {
    const double t = f / 4.0, a = t * M_PI / 2;  // slerp of a single-axis rotation is linear in angle
    // glTF-space expectations, then (x, y, z) -> (x, -z, y).
    const Eigen::Vector3d v0(0.5 + t, 0, 0);
    const Eigen::Vector3d v1(t - std::sin(a), 1 + std::cos(a), 0);
    // vertex 2 (0.25, 1.5): root part (0.25 + t, 1.5); child part: child-local (0.25, 0.5) rotated.
    const Eigen::Vector3d c2(t + 0.25 * std::cos(a) - 0.5 * std::sin(a), 1 + 0.25 * std::sin(a) + 0.5 * std::cos(a), 0);
    const Eigen::Vector3d v2 = 0.5 * Eigen::Vector3d(0.25 + t, 1.5, 0) + 0.5 * c2;
    const Eigen::Vector3d expected[3] = {v0, v1, v2};
    for (int i = 0; i < 3; ++i) {
      const float* p = v.frame(f) + 3 * i;
      EXPECT_NEAR(p[0], expected[i].x(), 1e-5) << "frame " << f << " vertex " << i;
      EXPECT_NEAR(p[1], -expected[i].z(), 1e-5) << "frame " << f << " vertex " << i;
      EXPECT_NEAR(p[2], expected[i].y(), 1e-5) << "frame " << f << " vertex " << i;
    }
  }
  // A fixed frame count past the end clamps to the last key.
  const VertexSequence longer = ReadVerticesGltf(dir / "avatar.glb", 4.0, 8);
  EXPECT_EQ(longer.frames, 8);
  EXPECT_NEAR(longer.frame(7)[3], v.frame(4)[3], 1e-6);
  fs::remove_all(dir);
}

TEST(TgtGltf, ErrorsNameTheFile) {
  const fs::path dir = fs::temp_directory_path() / ("sbmpd_gltf_bad_" + std::to_string(::getpid()));
  fs::create_directories(dir);
  std::ofstream(dir / "broken.glb") << "not a glb";
  try {
    ReadVerticesGltf(dir / "broken.glb", 30);
    ADD_FAILURE() << "no throw";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("broken.glb"), std::string::npos);
    EXPECT_EQ(std::string(e.what()).find('\n'), std::string::npos);
  }
  EXPECT_THROW(ReadVerticesGltf(dir / "missing.glb", 30), Error);
  fs::remove_all(dir);
}

// Regression (issue 12): a NaN keyframe time made the sampler's binary search index past the
// keyframes (a heap overread under ASan). Now: a one-line error naming the file.
TEST(TgtGltf, NonIncreasingOrNanKeyframeTimesAreAnError) {
  const fs::path dir = fs::temp_directory_path() / ("sbmpd_gltf_nan_" + std::to_string(::getpid()));
  fs::create_directories(dir);
  for (const auto& times : {std::vector<float>{0, std::nanf("")}, std::vector<float>{std::nanf(""), 1},
                            std::vector<float>{1, 0.5f}}) {
    ASSERT_TRUE(WriteTwoBoneGlb(dir / "avatar.glb", times));
    try {
      ReadVerticesGltf(dir / "avatar.glb", 30);
      ADD_FAILURE() << "no throw";
    } catch (const Error& e) {
      EXPECT_NE(std::string(e.what()).find("avatar.glb"), std::string::npos) << e.what();
      EXPECT_TRUE(std::string(e.what()).find("keyframe times") != std::string::npos ||
                  std::string(e.what()).find("non-finite") != std::string::npos) << e.what();
    }
  }
  fs::remove_all(dir);
}

// Regression (issue 12): a huge animation length at a high rate overflowed the frame count.
TEST(TgtGltf, FrameCountBeyondTheLimitIsAnError) {
  const fs::path dir = fs::temp_directory_path() / ("sbmpd_gltf_long_" + std::to_string(::getpid()));
  fs::create_directories(dir);
  ASSERT_TRUE(WriteTwoBoneGlb(dir / "avatar.glb", {0, 3e38f}));
  EXPECT_THROW(ReadVerticesGltf(dir / "avatar.glb", 1e6), Error);
  EXPECT_THROW(ReadVerticesGltf(dir / "avatar.glb", 30, int64_t{1} << 40), Error);
  fs::remove_all(dir);
}

// Regression (issue 12): out-of-range indices in the file were internal errors (std::out_of_range).
TEST(TgtGltf, GarbageBytesAreAnErrorNotACrash) {
  const fs::path dir = fs::temp_directory_path() / ("sbmpd_gltf_garbage_" + std::to_string(::getpid()));
  fs::create_directories(dir);
  ASSERT_TRUE(WriteTwoBoneGlb(dir / "avatar.glb"));
  std::ifstream in(dir / "avatar.glb", std::ios::binary);
  const std::string good((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  // Every single-byte change of the JSON chunk either loads or fails with sbmpd::Error.
  int errors = 0;
  for (size_t i = 20; i < std::min<size_t>(good.size(), 1200); i += 3) {
    std::string bad = good;
    bad[i] = static_cast<char>(bad[i] ^ 0x5A);
    try {
      ParseVerticesGltf(bad, "mutated.glb", false, dir, 30);
    } catch (const Error&) {
      ++errors;
    }
  }
  EXPECT_GT(errors, 0);
  fs::remove_all(dir);
}

}  // namespace
}  // namespace sbmpd
