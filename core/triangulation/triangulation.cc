#include "core/triangulation/triangulation.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include <Eigen/Eigenvalues>

#include "core/triangulation/view_labelling.h"

namespace sbmpd {

bool IntersectRays(const std::vector<RayObservation>& rays, const std::vector<double>& weights,
                   double min_eigen_ratio, Eigen::Vector3d* point_in_world) {
  if (rays.size() < 2) return false;
  // No baseline (every ray from one point): the rays meet at that point whatever they look at,
  // so the "intersection" would be the camera centre itself. Degenerate, not a joint.
  double baseline = 0;
  for (const RayObservation& r : rays) baseline = std::max(baseline, (r.origin - rays[0].origin).norm());
  if (!(baseline > kMinBaselineM)) return false;
  Eigen::Matrix3d A = Eigen::Matrix3d::Zero();
  Eigen::Vector3d b = Eigen::Vector3d::Zero();
  for (size_t i = 0; i < rays.size(); ++i) {
    const Eigen::Vector3d& d = rays[i].direction;
    const Eigen::Matrix3d P = Eigen::Matrix3d::Identity() - d * d.transpose();
    const double w = weights.empty() ? 1.0 : weights[i];
    A += w * P;
    b += w * (P * rays[i].origin);
  }
  Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eig;
  eig.computeDirect(A);
  const Eigen::Vector3d lambda = eig.eigenvalues();  // ascending
  if (!(lambda(2) > 0) || lambda(0) < min_eigen_ratio * lambda(2)) return false;
  // Solve with the eigen-decomposition (A is symmetric positive definite here).
  const Eigen::Matrix3d& V = eig.eigenvectors();
  const Eigen::Vector3d x = V * ((V.transpose() * b).array() / lambda.array()).matrix();
  if (!x.allFinite()) return false;
  *point_in_world = x;
  return true;
}

RayObservation MakeRay(const std::vector<Camera>& cameras, int camera, const Keypoint2D& keypoint) {
  RayObservation r;
  const Camera& cam = cameras[static_cast<size_t>(camera)];
  r.camera = camera;
  r.pixel = keypoint.pixel;
  r.confidence = keypoint.confidence;
  r.origin = cam.CenterInWorld();
  r.direction = PixelRayInWorld(cam, keypoint.pixel);
  return r;
}

namespace {

double ReprojectionError(const Camera& cam, const Eigen::Vector3d& X, const Eigen::Vector2d& observed) {
  Eigen::Vector2d px;
  if (!ProjectToPixel(cam, X, &px)) return std::numeric_limits<double>::infinity();  // behind the camera
  return (px - observed).norm();
}

}  // namespace

bool ClosestApproach(const RayObservation& a, const RayObservation& b, Eigen::Vector3d* midpoint, double* ta,
                     double* tb) {
  const Eigen::Vector3d w = a.origin - b.origin;
  const double c = a.direction.dot(b.direction), denom = 1.0 - c * c;
  if (!(denom > 1e-10)) return false;
  const double da = a.direction.dot(w), db = b.direction.dot(w);
  *ta = (c * db - da) / denom;
  *tb = (db - c * da) / denom;
  if (!(*ta > 1e-9) || !(*tb > 1e-9)) return false;
  *midpoint = 0.5 * ((a.origin + *ta * a.direction) + (b.origin + *tb * b.direction));
  return true;
}

double RayGapPx(double f, const RayObservation& r, const Eigen::Vector3d& X) {
  const Eigen::Vector3d v = X - r.origin;
  const double depth = v.dot(r.direction);
  if (!(depth > 1e-9)) return std::numeric_limits<double>::infinity();
  return f * (v - depth * r.direction).norm() / depth;
}

std::vector<RayObservation> ConsensusRays(const std::vector<Camera>& cameras, const std::vector<RayObservation>& rays,
                                          double px) {
  constexpr size_t kSeeds = 12;
  std::vector<size_t> seeds(rays.size());
  for (size_t i = 0; i < rays.size(); ++i) seeds[i] = i;
  std::stable_sort(seeds.begin(), seeds.end(), [&](size_t a, size_t b) { return rays[a].confidence > rays[b].confidence; });
  if (seeds.size() > kSeeds) seeds.resize(kSeeds);
  size_t best_count = 1;
  double best_sum = 0;
  Eigen::Vector3d best_x = Eigen::Vector3d::Zero();
  for (size_t i = 0; i < seeds.size(); ++i) {
    for (size_t k = i + 1; k < seeds.size(); ++k) {
      Eigen::Vector3d X;
      double ta, tb;
      if (!ClosestApproach(rays[seeds[i]], rays[seeds[k]], &X, &ta, &tb)) continue;
      size_t count = 0;
      double sum = 0;
      for (const RayObservation& r : rays) {
        const double e = RayGapPx(cameras[static_cast<size_t>(r.camera)].K(0, 0), r, X);
        if (e <= px) {
          ++count;
          sum += e;
        }
      }
      if (count > best_count || (count == best_count && count >= 2 && sum < best_sum)) {
        best_count = count;
        best_sum = sum;
        best_x = X;
      }
    }
  }
  std::vector<RayObservation> out;
  if (best_count < 2) return out;
  for (const RayObservation& r : rays) {
    if (RayGapPx(cameras[static_cast<size_t>(r.camera)].K(0, 0), r, best_x) <= px) out.push_back(r);
  }
  return out;
}

JointTriangulation TriangulateJoint(const std::vector<Camera>& cameras, std::vector<RayObservation> rays,
                                    const TriangulationOptions& options) {
  JointTriangulation out;
  rays.erase(std::remove_if(rays.begin(), rays.end(),
                            [&](const RayObservation& r) { return !(r.confidence >= options.min_confidence) || r.confidence <= 0.0; }),
             rays.end());
  const int min_views = std::max(2, options.min_views);
  if (static_cast<int>(rays.size()) < min_views) {
    out.status = JointStatus::kTooFewViews;
    out.views_used = static_cast<int>(rays.size());
    return out;
  }
  std::vector<double> weights;
  auto fill_weights = [&]() {
    weights.clear();
    if (options.weight_by_confidence) for (const auto& r : rays) weights.push_back(r.confidence);
  };
  std::vector<double> errors(rays.size());
  Eigen::Vector3d X;
  bool consensus_tried = false;
  for (;;) {
    fill_weights();
    if (!IntersectRays(rays, weights, options.min_eigen_ratio, &X)) {
      out.status = JointStatus::kDegenerate;
      out.views_used = static_cast<int>(rays.size());
      return out;
    }
    errors.resize(rays.size());
    size_t worst = 0;
    for (size_t i = 0; i < rays.size(); ++i) {
      errors[i] = ReprojectionError(cameras[static_cast<size_t>(rays[i].camera)], X, rays[i].pixel);
      if (errors[i] > errors[worst]) worst = i;
    }
    const bool robust = options.max_reprojection_px > 0;
    if (robust && options.consensus && !consensus_tried && errors[worst] > options.max_reprojection_px &&
        static_cast<int>(rays.size()) > min_views) {
      consensus_tried = true;
      std::vector<RayObservation> agree = ConsensusRays(cameras, rays, options.max_reprojection_px);
      if (static_cast<int>(agree.size()) >= min_views && agree.size() < rays.size()) {
        for (const RayObservation& r : rays) {
          const bool kept = std::any_of(agree.begin(), agree.end(), [&](const RayObservation& a) { return a.camera == r.camera; });
          if (!kept) out.rejected_cameras.push_back(r.camera);
        }
        rays = std::move(agree);
        continue;
      }
    }
    if (robust && errors[worst] > options.max_reprojection_px && static_cast<int>(rays.size()) > min_views) {
      out.rejected_cameras.push_back(rays[worst].camera);
      rays.erase(rays.begin() + static_cast<std::ptrdiff_t>(worst));
      continue;
    }
    break;
  }
  // Behind every camera that sees it: the rays' least-squares point is a mirror image, not the
  // joint (a calibration whose rotations look away from the scene).
  bool in_front_of_any = false;
  for (const RayObservation& r : rays) {
    const Camera& cam = cameras[static_cast<size_t>(r.camera)];
    in_front_of_any = in_front_of_any || (cam.cam_from_world_R * X + cam.cam_from_world_t).z() > 1e-9;
  }
  if (!in_front_of_any) {
    out.status = JointStatus::kDegenerate;
    out.behind_cameras = true;
    out.views_used = static_cast<int>(rays.size());
    return out;
  }
  out.status = JointStatus::kOk;
  out.point_in_world = X;
  out.views_used = static_cast<int>(rays.size());
  double sum2 = 0;
  out.residuals_px.reserve(rays.size());
  for (size_t i = 0; i < rays.size(); ++i) {
    sum2 += errors[i] * errors[i];
    out.residuals_px.emplace_back(rays[i].camera, errors[i]);
  }
  out.rms_reprojection_px = std::sqrt(sum2 / rays.size());
  return out;
}

FrameTriangulation TriangulateFrame(const std::vector<Camera>& cameras,
                                    const std::vector<PersonKeypoints>& detections,
                                    const TriangulationOptions& options) {
  FrameTriangulation out;
  // Every usable observation's ray, once (camera-major); the labelling reads the same table.
  const size_t nc = std::min(detections.size(), cameras.size());
  std::vector<RayObservation> table(nc * kNumJoints);
  std::vector<uint8_t> present(nc * kNumJoints, 0);
  for (size_t c = 0; c < nc; ++c) {
    const PersonKeypoints& person = detections[c];
    for (int j = 0; j < kNumJoints && static_cast<size_t>(j) < person.size(); ++j) {
      const Keypoint2D& kp = person[static_cast<size_t>(j)];
      if (kp.confidence <= 0.0 || kp.confidence < options.min_confidence) continue;
      table[c * kNumJoints + static_cast<size_t>(j)] = MakeRay(cameras, static_cast<int>(c), kp);
      present[c * kNumJoints + static_cast<size_t>(j)] = 1;
    }
  }
  ViewLabels labels;
  if (options.view_labelling) {
    labels = LabelViews(cameras, table, present, options);
    out.flipped_cameras = std::move(labels.flipped_views);
    out.flipped_pairs = std::move(labels.flipped_pairs);
  }
  std::vector<RayObservation> rays;
  rays.reserve(nc);
  for (int j = 0; j < kNumJoints; ++j) {
    rays.clear();
    for (size_t c = 0; c < nc; ++c) {
      const bool swapped = !labels.swap.empty() && labels.swap[c * kNumJoints + static_cast<size_t>(j)];
      const size_t jj = static_cast<size_t>(swapped ? options.mirror[static_cast<size_t>(j)] : j);
      if (present[c * kNumJoints + jj]) rays.push_back(table[c * kNumJoints + jj]);
    }
    out.joints[j] = TriangulateJoint(cameras, rays, options);
    if (out.joints[j].status == JointStatus::kOk) out.pose[j] = out.joints[j].point_in_world;
  }
  return out;
}

}  // namespace sbmpd
