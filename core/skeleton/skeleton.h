// A sequence of 3D BODY_25 skeletons, world metres, Z up. Missing joints are NaN.
#pragma once

#include <array>
#include <cmath>
#include <filesystem>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "core/skeleton/body25.h"

namespace sbmpd {

// One frame: 25 joint positions in world coordinates (points_in_world); NaN = missing.
using Pose = std::array<Eigen::Vector3d, kNumJoints>;

inline bool JointPresent(const Pose& pose, int j) { return std::isfinite(pose[j].x()); }
inline Pose MissingPose() {
  Pose p;
  p.fill(Eigen::Vector3d::Constant(std::nan("")));
  return p;
}

// A named extra per-frame column carried through the CSV (e.g. views used, reprojection error).
struct ExtraColumn {
  std::string name;
  std::vector<double> values;  // one per frame; NaN writes an empty cell
};

struct SkeletonSequence {
  std::vector<long long> frame_numbers;  // the CSV's `frame` column
  std::vector<Pose> poses;               // same length
  std::vector<ExtraColumn> extras;       // optional, written after the joint columns

  size_t size() const { return poses.size(); }
};

// Skeleton CSV (docs/formats.md): header `frame,Nose_x,Nose_y,Nose_z,...,RHeel_z[,extras...]`,
// one row per frame, empty cell = missing. Numbers are written with 17 significant digits
// trimmed of trailing noise ("%.10g" in metres: 0.1 um, far below any measurement here).
// Throws sbmpd::Error("<path>: line N: <problem>") on malformed input.
// Reads at most kMaxTextFileBytes (docs/limits.md); messages quote cells shortened and printable.
SkeletonSequence ReadSkeletonCsv(const std::filesystem::path& path);
// The same from the file's text; `source` names it in errors.
SkeletonSequence ParseSkeletonCsv(const std::string& text, const std::string& source);
void WriteSkeletonCsv(const std::filesystem::path& path, const SkeletonSequence& seq);

}  // namespace sbmpd
