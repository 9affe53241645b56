#include "core/skeleton/trc.h"

#include <gtest/gtest.h>

#include <filesystem>
#include <unistd.h>

#include "core/io/atomic_file.h"
#include "core/io/error.h"

namespace sbmpd {
namespace {

std::filesystem::path TempPath(const std::string& name) {
  auto d = std::filesystem::temp_directory_path() / ("sbmpd_trc_test_" + std::to_string(::getpid()));
  std::filesystem::create_directories(d);
  return d / name;
}

std::vector<std::string> Lines(const std::string& text) {
  std::vector<std::string> out;
  size_t b = 0;
  for (size_t e; (e = text.find('\n', b)) != std::string::npos; b = e + 1) out.push_back(text.substr(b, e - b));
  return out;
}

TEST(Trc, AxisMappingIsPose2SimsZupToYup) {
  const Eigen::Vector3d w(1, 2, 3);  // x forward, y left, z up
  EXPECT_EQ(TrcFromWorld(w), Eigen::Vector3d(2, 3, 1));
  EXPECT_EQ(WorldFromTrc(TrcFromWorld(w)), w);
  EXPECT_EQ(TrcFromWorld(Eigen::Vector3d(0, 0, 1.7)).y(), 1.7);  // up is TRC's Y
}

TEST(Trc, WriteLayoutAndRoundTrip) {
  SkeletonSequence s;
  s.frame_numbers = {0, 1, 2};
  for (int f = 0; f < 3; ++f) {
    Pose p;
    for (int j = 0; j < kNumJoints; ++j) p[j] = Eigen::Vector3d(0.01 * j + f, -0.5 + 0.001 * j, 1.0 + 0.1 * f);
    s.poses.push_back(p);
  }
  s.poses[1][3] = Eigen::Vector3d::Constant(std::nan(""));  // RElbow missing at frame 1
  const auto path = TempPath("walk.trc");
  WriteTrc(path, s, 60.0);
  const std::string text = ReadFile(path);
  const auto lines = Lines(text);
  ASSERT_EQ(lines.size(), 5u + 3u);
  EXPECT_EQ(lines[0], "PathFileType\t4\t(X/Y/Z)\twalk.trc");
  EXPECT_EQ(lines[1], "DataRate\tCameraRate\tNumFrames\tNumMarkers\tUnits\tOrigDataRate\tOrigDataStartFrame\tOrigNumFrames");
  EXPECT_EQ(lines[2], "60\t60\t3\t25\tm\t60\t0\t3");
  EXPECT_EQ(lines[3].rfind("Frame#\tTime\tNose\t\t\tNeck\t\t\tRShoulder", 0), 0u);
  EXPECT_EQ(lines[3].substr(lines[3].size() - 7), "RHeel\t\t");
  EXPECT_EQ(lines[4].rfind("\t\tX1\tY1\tZ1\tX2", 0), 0u);
  // Row 1 (frame 0): Frame# 1, Time 1/60, Nose (TRC) = (y, z, x) of (0, -0.5, 1).
  EXPECT_EQ(lines[5].rfind("1\t0.01666666667\t-0.5\t1\t0\t", 0), 0u) << lines[5];
  EXPECT_NE(lines[6].find("\t\t\t\t"), std::string::npos);  // the missing RElbow: empty fields

  const TrcData back = ReadTrc(path);
  EXPECT_EQ(back.markers.size(), 25u);
  EXPECT_DOUBLE_EQ(back.data_rate, 60.0);
  EXPECT_EQ(back.frames, (std::vector<long long>{1, 2, 3}));
  const SkeletonSequence t = SkeletonFromTrc(back);
  EXPECT_EQ(t.frame_numbers, s.frame_numbers);
  for (size_t f = 0; f < 3; ++f) {
    for (int j = 0; j < kNumJoints; ++j) {
      if (f == 1 && j == 3) {
        EXPECT_FALSE(JointPresent(t.poses[f], j));
        continue;
      }
      EXPECT_NEAR((t.poses[f][j] - s.poses[f][j]).norm(), 0.0, 1e-9) << f << " " << j;
    }
  }
}

TEST(Trc, ReadsMillimetresAndIgnoresForeignMarkers) {
  const auto path = TempPath("mm.trc");
  WriteFileAtomic(path,
                  "PathFileType  4\t(X/Y/Z) somewhere\n"
                  "DataRate\tCameraRate\tNumFrames\tNumMarkers\tUnits\tOrigDataRate\tOrigDataStartFrame\tOrigNumFrames\n"
                  "60.0\t60.0\t1\t2\tmm\t60.0\t0\t1\n"
                  "Frame#\tTime\tHead\t\t\tNeck\t\t\n"
                  "\t\tX1\tY1\tZ1\tX2\tY2\tZ2\n"
                  "\n"
                  "1\t0.0166667\t1\t2\t3\t100\t1500\t20\n");
  const TrcData d = ReadTrc(path);
  EXPECT_EQ(d.units, "mm");
  const SkeletonSequence s = SkeletonFromTrc(d);
  ASSERT_EQ(s.size(), 1u);
  EXPECT_NEAR((s.poses[0][1] - Eigen::Vector3d(0.02, 0.1, 1.5)).norm(), 0.0, 1e-12);  // Neck, world Z up
  EXPECT_FALSE(JointPresent(s.poses[0], 0));                                          // Head is not BODY_25
}

TEST(Trc, MalformedFilesAreErrors) {
  auto expect_error = [](const std::string& text, const std::string& needle) {
    const auto path = TempPath("bad.trc");
    WriteFileAtomic(path, text);
    try {
      ReadTrc(path);
      ADD_FAILURE() << text;
    } catch (const Error& e) {
      EXPECT_NE(std::string(e.what()).find(needle), std::string::npos) << e.what();
      EXPECT_EQ(std::string(e.what()).rfind(path.string(), 0), 0u) << e.what();
    }
  };
  const std::string head = "PathFileType\t4\t(X/Y/Z)\tx.trc\nDataRate\tNumFrames\tNumMarkers\tUnits\n60\t1\t1\tm\n";
  expect_error("hello\n", "not a TRC file");
  expect_error(head + "Frame#\tTime\tA\t\t\tB\t\t\n\t\tX1\n1\t0\t1\t2\t3\n", "2 marker names, NumMarkers says 1");
  expect_error(head + "Frame#\tTime\tA\t\t\n\t\tX1\tY1\tZ1\n1\t0\t1\t2\n", "4 fields, expected 5");
  expect_error(head + "Frame#\tTime\tA\t\t\n\t\tX1\tY1\tZ1\n1\t0\t1\tabc\t3\n", "'abc' is not a number");
  expect_error(head + "Frame#\tTime\tA\t\t\n\t\tX1\tY1\tZ1\n", "0 frame rows, NumFrames says 1");
  expect_error("PathFileType\t4\nDataRate\tNumMarkers\tUnits\n60\t1\tinch\n", "unknown Units 'inch'");
  // Issue 25: huge finite coordinates (1e300 made every distance inf downstream).
  expect_error(head + "Frame#\tTime\tA\t\t\n\t\tX1\tY1\tZ1\n1\t0\t1\t1e300\t3\n", "beyond 1e4 m");
}

// Regression (issue 12): NumFrames / NumMarkers / Frame# of 1e300 were cast to integers unchecked.
TEST(Trc, HugeCountsAreErrors) {
  auto error_of = [](const std::string& text) {
    const auto path = TempPath("huge.trc");
    WriteFileAtomic(path, text);
    try {
      ReadTrc(path);
    } catch (const Error& e) {
      return std::string(e.what());
    }
    return std::string();
  };
  const std::string markers = "Frame#\tTime\tA\t\t\n\t\tX1\tY1\tZ1\n";
  EXPECT_NE(error_of("PathFileType\t4\nDataRate\tNumFrames\tNumMarkers\tUnits\n60\t1e300\t1\tm\n" + markers)
                .find("NumFrames '1e300' is not a count"),
            std::string::npos);
  EXPECT_NE(error_of("PathFileType\t4\nDataRate\tNumFrames\tNumMarkers\tUnits\n60\t1\t1e300\tm\n" + markers)
                .find("NumMarkers '1e300'"),
            std::string::npos);
  EXPECT_NE(error_of("PathFileType\t4\nDataRate\tNumFrames\tNumMarkers\tUnits\nnan\t1\t1\tm\n" + markers).find("DataRate"),
            std::string::npos);
  EXPECT_NE(error_of("PathFileType\t4\nDataRate\tNumFrames\tNumMarkers\tUnits\n60\t1\t1\tm\n" + markers + "1e300\t0\t1\t2\t3\n")
                .find("Frame# '1e300'"),
            std::string::npos);
}
}  // namespace
}  // namespace sbmpd
