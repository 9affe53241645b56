// OpenPose BODY_25: the internal skeleton of sbmpd (method.md "Conventions").
#pragma once

#include <array>
#include <string>

namespace sbmpd {

constexpr int kNumJoints = 25;

// Joint names in BODY_25 order, as OpenPose spells them (the skeleton CSV headers use these).
inline const std::array<std::string, kNumJoints>& Body25JointNames() {
  static const std::array<std::string, kNumJoints> names = {
      "Nose",     "Neck",      "RShoulder", "RElbow",    "RWrist", "LShoulder", "LElbow",
      "LWrist",   "MidHip",    "RHip",      "RKnee",     "RAnkle", "LHip",      "LKnee",
      "LAnkle",   "REye",      "LEye",      "REar",      "LEar",   "LBigToe",   "LSmallToe",
      "LHeel",    "RBigToe",   "RSmallToe", "RHeel"};
  return names;
}

// For each joint, the joint with the opposite side label (itself for centre joints): used to
// model and to detect left/right swaps.
inline const std::array<int, kNumJoints>& Body25MirrorJoint() {
  static const std::array<int, kNumJoints> mirror = {0,  1,  5,  6,  7,  2,  3,  4,  8,
                                                     12, 13, 14, 9,  10, 11, 16, 15, 18,
                                                     17, 22, 23, 24, 19, 20, 21};
  return mirror;
}

}  // namespace sbmpd
