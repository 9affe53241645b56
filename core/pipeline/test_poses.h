// Test skeletons for the streaming path's tests (streaming_test.cc, stream_clips_test.cc) and the
// cut gate's (core/matching/cut_gate_test.cc): a noisy walk with missing joints and frames (NaN
// entries of S') and stretches held perfectly still (flat basins for the plateau search), and a
// study config with the knobs the tests turn.
#pragma once

#include <cstdint>
#include <limits>
#include <random>
#include <string>
#include <vector>

#include "core/config/study_config.h"
#include "core/skeleton/skeleton.h"
#include "core/synthetic/synthetic.h"

namespace sbmpd {

// A walking skeleton with openpose-like jitter, a few missing joints and whole missing frames, and
// stretches held perfectly still (exact ties in S: flat basins for the plateau search).
inline std::vector<Pose> NoisyWalk(int frames, uint32_t seed, double yaw, bool holes, int still_every = 0) {
  std::vector<Pose> poses = MakeWalkingSkeleton(frames, frames / 10, yaw);
  std::mt19937 rng(seed);
  std::normal_distribution<double> noise(0.0, 0.01);
  std::uniform_int_distribution<int> joint(0, kNumJoints - 1);
  for (Pose& p : poses)
    for (auto& v : p) v += Eigen::Vector3d(noise(rng), noise(rng), noise(rng));
  if (still_every > 0) {
    for (int f = 0; f + 6 < frames; f += still_every)
      for (int k = 1; k < 6; ++k) poses[static_cast<size_t>(f + k)] = poses[static_cast<size_t>(f)];
  }
  if (holes) {
    const double nan = std::numeric_limits<double>::quiet_NaN();
    for (int f = 3; f < frames; f += 17) poses[static_cast<size_t>(f)][static_cast<size_t>(joint(rng))].setConstant(nan);
    for (int f = 11; f < frames; f += 53) poses[static_cast<size_t>(f)] = MissingPose();
  }
  return poses;
}

inline StudyConfig TestConfig(int m, const std::string& weights, double threshold, double max_joint) {
  StudyConfig c = DefaultStudyConfig();
  c.similarity.window_m = m;
  c.similarity.joint_weights = weights;
  c.matching.threshold = threshold;
  c.matching.max_mean_joint_m = max_joint;
  return c;
}

}  // namespace sbmpd
