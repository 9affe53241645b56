// A rig layout file (rigs/studio53.json and files of its format) turned into calibrated cameras,
// with the same maths as blender_scripts/sbmpd_rig.py (load_rig, look_at_cam_from_world,
// select_cameras), so the synthetic capture and the Blender export use one studio:
// - intrinsics: fx = fy = (W / 2) / tan(horizontal_fov / 2), cx = W / 2 - 0.5, cy = H / 2 - 0.5;
//   distortion from "distortions" (k1, k2, p1, p2[, k3]);
// - tower k (of `count`) at angle first_angle_deg + 360 k / count on the circle of radius_m, one
//   camera per entry of heights_m, all aimed at aim_point; then each "overhead" entry, aimed at
//   its own aim_point; indices in that order, names from name_format ("cam_{index:02d}");
// - orientation: look-at with world +Z up in the image; a camera looking (nearly) straight down
//   uses up_hint_when_looking_straight_down instead of world Z.
#pragma once

#include <string>
#include <string_view>
#include <vector>

#include <Eigen/Core>

#include "core/camera/camera.h"

namespace sbmpd {

struct RigLayout {
  std::string name;
  std::vector<Camera> cameras;  // rig order: tower 0 levels 0.., tower 1 .., then the overhead ones
  int towers = 0, levels = 0;   // tower camera (t, l) has index t * levels + l
  std::vector<Eigen::Vector3d> aim_points_in_world;  // per camera, what it looks at
  // The subset rule (the file's "subset" section, applied by RigSubsetIndices).
  std::vector<int> tower_order, level_order, overhead_order;
};

// Parses a layout document; `source` names it in errors (sbmpd::Error, one line).
RigLayout ParseRigLayout(std::string_view json, const std::string& source);

// rigs/studio53.json as compiled into the library (core/io/embedded_files.h), parsed once.
const RigLayout& StudioRigLayout();

// The --cameras N subset of the rig file's "subset" rule (sbmpd_rig.select_cameras), as indices
// into rig.cameras:
// n_overhead = round(N * overhead / total) overhead cameras in overhead_order, and N - n_overhead
// tower cameras in round-robin order (round r, i-th tower visited: tower_order[i] at level
// level_order[(r + i) mod levels]); ascending (rig order). N >= the rig's size keeps every
// camera; N <= 0 is an error.
std::vector<int> RigSubsetIndices(const RigLayout& rig, int n);

// OpenCV cam_from_world rotation of a camera at `eye` looking at `target` (rows: image right,
// image down, viewing direction in world), world +Z up in the image; `up_hint` replaces +Z when
// the view is (nearly) vertical. sbmpd_rig.look_at_cam_from_world.
Eigen::Matrix3d LookAtCamFromWorld(const Eigen::Vector3d& eye, const Eigen::Vector3d& target,
                                   const Eigen::Vector3d& up_hint);

}  // namespace sbmpd
