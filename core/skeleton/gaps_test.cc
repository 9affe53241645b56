#include "core/skeleton/gaps.h"

#include <gtest/gtest.h>

#include "core/io/error.h"

namespace sbmpd {
namespace {

// Joint 0 moves along x: x = frame number; present where `present` says.
SkeletonSequence Line(const std::vector<long long>& frames, const std::vector<bool>& present) {
  SkeletonSequence s;
  s.frame_numbers = frames;
  for (size_t i = 0; i < frames.size(); ++i) {
    Pose p = MissingPose();
    p[1] = Eigen::Vector3d(0, 0, 1);  // joint 1 always present
    if (present[i]) p[0] = Eigen::Vector3d(double(frames[i]), 2.0 * frames[i], 1.0);
    s.poses.push_back(p);
  }
  return s;
}

TEST(Gaps, ShortInteriorGapsAreInterpolatedLinearly) {
  //            0     1      2      3      4     5     6      7     8
  auto s = Line({0, 1, 2, 3, 4, 5, 6, 7, 8}, {true, false, false, false, true, true, false, true, true});
  const GapReport r = FillGaps(&s, 3);
  EXPECT_EQ(r.gaps_filled, 2);
  EXPECT_EQ(r.joints_filled, 4);
  for (long long f = 0; f < 9; ++f) {
    ASSERT_TRUE(JointPresent(s.poses[static_cast<size_t>(f)], 0)) << f;
    EXPECT_NEAR(s.poses[static_cast<size_t>(f)][0].x(), double(f), 1e-12);
    EXPECT_NEAR(s.poses[static_cast<size_t>(f)][0].y(), 2.0 * f, 1e-12);
  }
}

TEST(Gaps, LongGapsAndEndsStayMissing) {
  auto s = Line({0, 1, 2, 3, 4, 5, 6, 7, 8, 9}, {false, true, false, false, false, false, true, true, false, false});
  const GapReport r = FillGaps(&s, 3);  // the interior gap has 4 frames: too long
  EXPECT_EQ(r.gaps_filled, 0);
  EXPECT_EQ(r.joints_filled, 0);
  EXPECT_EQ(r.gaps_left, 3);  // leading, interior, trailing
  for (size_t f : {0u, 2u, 3u, 4u, 5u, 8u, 9u}) EXPECT_FALSE(JointPresent(s.poses[f], 0)) << f;
  auto t = Line({0, 1, 2, 3, 4, 5, 6, 7, 8, 9}, {false, true, false, false, false, false, true, true, false, false});
  EXPECT_EQ(FillGaps(&t, 4).gaps_filled, 1);   // 4 frames: filled at max_gap 4
  EXPECT_NEAR(t.poses[3][0].x(), 3.0, 1e-12);
  auto u = Line({0, 1, 2}, {true, false, true});
  EXPECT_EQ(FillGaps(&u, 0).joints_filled, 0);  // 0 = off
  EXPECT_FALSE(JointPresent(u.poses[1], 0));
}

TEST(Gaps, LengthCountsFrameNumbersNotRows) {
  // Rows 0, 1, 6: the joint is missing at frame 1, and frames 2..5 are not in the sequence at all,
  // so the gap between frames 0 and 6 is 5 frames long.
  auto s = Line({0, 1, 6}, {true, false, true});
  EXPECT_EQ(FillGaps(&s, 4).joints_filled, 0);
  EXPECT_EQ(FillGaps(&s, 5).joints_filled, 1);
  EXPECT_NEAR(s.poses[1][0].x(), 1.0, 1e-12);  // interpolated in frame number: t = 1/6
}

TEST(Gaps, FrameNumbersMustIncrease) {
  auto s = Line({0, 2, 1}, {true, true, true});
  EXPECT_THROW(FillGaps(&s, 5), Error);
}

}  // namespace
}  // namespace sbmpd
