// Pinhole camera with OpenCV's radial-tangential distortion (k1, k2, p1, p2, k3).
// Convention (method.md): x_cam = R * X_world + t (cam_from_world), camera looks down +Z,
// +Y down; pixel origin top-left, pixel centres at integer coordinates.
#pragma once

#include <array>
#include <string>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>

namespace sbmpd {

struct Camera {
  std::string name;
  int width = 0, height = 0;
  Eigen::Matrix3d K = Eigen::Matrix3d::Identity();      // [fx s cx; 0 fy cy; 0 0 1]
  std::array<double, 5> dist = {0, 0, 0, 0, 0};          // k1 k2 p1 p2 k3
  Eigen::Matrix3d cam_from_world_R = Eigen::Matrix3d::Identity();
  Eigen::Vector3d cam_from_world_t = Eigen::Vector3d::Zero();

  // Camera centre in world coordinates, o = -R^T t.
  Eigen::Vector3d CenterInWorld() const { return -cam_from_world_R.transpose() * cam_from_world_t; }
  bool HasDistortion() const;
};

// Applies the distortion model to normalised coordinates (x/z, y/z).
Eigen::Vector2d Distort(const std::array<double, 5>& dist, const Eigen::Vector2d& normalised);

// Inverts Distort by Newton iteration run to convergence (residual < 1e-15), so round trips
// are exact to ~1e-13 for realistic lenses; agrees with cv::undistortPoints (camera_test.cc).
Eigen::Vector2d Undistort(const std::array<double, 5>& dist, const Eigen::Vector2d& distorted);

// Projects a world point to pixels. Returns false (and leaves `pixel` untouched) when the point
// is not in front of the camera (z <= 1e-9).
bool ProjectToPixel(const Camera& cam, const Eigen::Vector3d& point_in_world, Eigen::Vector2d* pixel);

// The unit viewing ray through a (distorted) pixel, in world coordinates: d = normalise(R^T [xn, yn, 1]).
Eigen::Vector3d PixelRayInWorld(const Camera& cam, const Eigen::Vector2d& pixel);

// What is wrong with a camera's parameters, or "" when nothing is: size outside
// [1, kMaxImageSidePx], a non-finite or non-positive focal length, a K whose lower part is not
// [0 fy cy; 0 0 1], non-finite distortion, a cam_from_world_R that is not a rotation (R^T R = I
// and det R = +1 within 1e-6), or a translation that is not finite or farther than 1e5 m.
std::string CameraProblem(const Camera& cam);

// Warnings about a rig's geometry that make triangulation meaningless, one line each naming the
// cameras: every camera at one point (centres within 1 mm: no baseline, every ray meets at the
// centre), and pairs of cameras at the same point looking the same way (a duplicated table).
std::vector<std::string> RigGeometryWarnings(const std::vector<Camera>& cameras);

// Rodrigues vector <-> rotation matrix.
Eigen::Matrix3d RotationFromRodrigues(const Eigen::Vector3d& rvec);
Eigen::Vector3d RodriguesFromRotation(const Eigen::Matrix3d& R);

}  // namespace sbmpd
