#include "core/camera/camera.h"

#include <algorithm>
#include <cmath>
#include <string>
#include <vector>

#include "core/io/limits.h"

namespace sbmpd {

bool Camera::HasDistortion() const {
  for (double d : dist) if (d != 0.0) return true;
  return false;
}

Eigen::Vector2d Distort(const std::array<double, 5>& d, const Eigen::Vector2d& n) {
  const double x = n.x(), y = n.y();
  const double r2 = x * x + y * y;
  const double radial = 1.0 + r2 * (d[0] + r2 * (d[1] + r2 * d[4]));
  const double xd = x * radial + 2.0 * d[2] * x * y + d[3] * (r2 + 2.0 * x * x);
  const double yd = y * radial + d[2] * (r2 + 2.0 * y * y) + 2.0 * d[3] * x * y;
  return {xd, yd};
}

Eigen::Vector2d Undistort(const std::array<double, 5>& d, const Eigen::Vector2d& distorted) {
  // Newton's method on Distort(n) = distorted, started at the distorted point; converges in a
  // few steps for any realistic lens (quadratically), where OpenCV's fixed-point scheme needs tens.
  Eigen::Vector2d n = distorted;
  for (int it = 0; it < 50; ++it) {
    const double x = n.x(), y = n.y();
    const double r2 = x * x + y * y;
    const double radial = 1.0 + r2 * (d[0] + r2 * (d[1] + r2 * d[4]));
    const double drad = d[0] + r2 * (2.0 * d[1] + 3.0 * r2 * d[4]);  // d radial / d r2
    const double xd = x * radial + 2.0 * d[2] * x * y + d[3] * (r2 + 2.0 * x * x);
    const double yd = y * radial + d[2] * (r2 + 2.0 * y * y) + 2.0 * d[3] * x * y;
    const double ex = xd - distorted.x(), ey = yd - distorted.y();
    if (ex * ex + ey * ey < 1e-30) break;
    const double jxx = radial + 2.0 * x * x * drad + 2.0 * d[2] * y + 6.0 * d[3] * x;
    const double jxy = 2.0 * x * y * drad + 2.0 * d[2] * x + 2.0 * d[3] * y;
    const double jyy = radial + 2.0 * y * y * drad + 6.0 * d[2] * y + 2.0 * d[3] * x;
    const double det = jxx * jyy - jxy * jxy;
    if (!(std::abs(det) > 1e-300)) break;
    n.x() -= (jyy * ex - jxy * ey) / det;
    n.y() -= (jxx * ey - jxy * ex) / det;
  }
  return n;
}

bool ProjectToPixel(const Camera& cam, const Eigen::Vector3d& X, Eigen::Vector2d* pixel) {
  const Eigen::Vector3d c = cam.cam_from_world_R * X + cam.cam_from_world_t;
  if (c.z() <= 1e-9) return false;
  Eigen::Vector2d n(c.x() / c.z(), c.y() / c.z());
  if (cam.HasDistortion()) n = Distort(cam.dist, n);
  const Eigen::Matrix3d& K = cam.K;
  *pixel = Eigen::Vector2d(K(0, 0) * n.x() + K(0, 1) * n.y() + K(0, 2), K(1, 1) * n.y() + K(1, 2));
  return true;
}

Eigen::Vector3d PixelRayInWorld(const Camera& cam, const Eigen::Vector2d& pixel) {
  const Eigen::Matrix3d& K = cam.K;
  const double yn = (pixel.y() - K(1, 2)) / K(1, 1);
  const double xn = (pixel.x() - K(0, 2) - K(0, 1) * yn) / K(0, 0);
  Eigen::Vector2d n(xn, yn);
  if (cam.HasDistortion()) n = Undistort(cam.dist, n);
  return (cam.cam_from_world_R.transpose() * Eigen::Vector3d(n.x(), n.y(), 1.0)).normalized();
}

std::string CameraProblem(const Camera& cam) {
  if (cam.width < 1 || cam.height < 1 || cam.width > kMaxImageSidePx || cam.height > kMaxImageSidePx)
    return "size must be 1 .. " + std::to_string(kMaxImageSidePx) + " pixels a side";
  const Eigen::Matrix3d& K = cam.K;
  if (!K.allFinite()) return "matrix has a non-finite entry";
  if (!(K(0, 0) > 0) || !(K(1, 1) > 0)) return "focal lengths must be positive";
  if (K(1, 0) != 0 || K(2, 0) != 0 || K(2, 1) != 0 || K(2, 2) != 1)
    return "matrix must be [[fx, s, cx], [0, fy, cy], [0, 0, 1]]";
  for (double d : cam.dist)
    if (!std::isfinite(d)) return "distortions have a non-finite entry";
  const Eigen::Matrix3d& R = cam.cam_from_world_R;
  if (!R.allFinite() || (R.transpose() * R - Eigen::Matrix3d::Identity()).cwiseAbs().maxCoeff() > 1e-6 ||
      std::abs(R.determinant() - 1.0) > 1e-6)
    return "rotation is not a rotation (R^T R must be I and det R = 1; a Rodrigues vector of huge or "
           "non-finite length?)";
  if (!cam.cam_from_world_t.allFinite() || cam.cam_from_world_t.norm() > 1e5)
    return "translation must be finite and within 1e5 m (metres expected)";
  return "";
}

std::vector<std::string> RigGeometryWarnings(const std::vector<Camera>& cameras) {
  std::vector<std::string> out;
  if (cameras.size() < 2) return out;
  double spread = 0;
  const Eigen::Vector3d first = cameras[0].CenterInWorld();
  for (const Camera& c : cameras) spread = std::max(spread, (c.CenterInWorld() - first).norm());
  if (!(spread > 1e-3)) {
    out.push_back("all " + std::to_string(cameras.size()) +
                  " cameras are at one point (centres within 1 mm): no baseline, nothing can be triangulated");
    return out;
  }
  for (size_t a = 0; a < cameras.size(); ++a)
    for (size_t b = a + 1; b < cameras.size(); ++b) {
      const double apart = (cameras[a].CenterInWorld() - cameras[b].CenterInWorld()).norm();
      const double turn = (cameras[a].cam_from_world_R - cameras[b].cam_from_world_R).cwiseAbs().maxCoeff();
      if (apart < 1e-3 && turn < 1e-6)
        out.push_back("cameras '" + cameras[a].name + "' and '" + cameras[b].name +
                      "' have the same position and orientation (a duplicated calibration table?)");
    }
  return out;
}

Eigen::Matrix3d RotationFromRodrigues(const Eigen::Vector3d& rvec) {
  const double angle = rvec.norm();
  if (angle < 1e-300) return Eigen::Matrix3d::Identity();
  return Eigen::AngleAxisd(angle, rvec / angle).toRotationMatrix();
}

Eigen::Vector3d RodriguesFromRotation(const Eigen::Matrix3d& R) {
  const Eigen::AngleAxisd aa(R);
  return aa.axis() * aa.angle();
}

}  // namespace sbmpd
