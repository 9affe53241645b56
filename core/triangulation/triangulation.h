// Multi-view triangulation of 2D joints (method.md section 3): each observation is a ray through
// its calibrated camera; the 3D joint is the point with the least (weighted) sum of squared
// distances to the rays,
//   [ sum_c w_c (I - d_c d_c^T) ] X = sum_c w_c (I - d_c d_c^T) o_c,
// with optional greedy rejection of the worst view while its reprojection error exceeds a bound.
#pragma once

#include <array>
#include <vector>

#include <Eigen/Core>

#include "core/camera/camera.h"
#include "core/keypoints/keypoint_model.h"
#include "core/keypoints/openpose_json.h"
#include "core/skeleton/skeleton.h"

namespace sbmpd {

struct TriangulationOptions {
  double min_confidence = 0.3;  // triangulation.min_confidence: observations below are dropped
  int min_views = 2;            // triangulation.min_views: fewer usable rays -> joint missing
  // Robust rejection: while the worst view's reprojection error (px) exceeds this and more than
  // min_views remain, drop that view and solve again. 0 = plain least squares (the poster's).
  // Default 20 px: ~4x the visible-joint noise of the openpose-like profile on the 53-camera rig
  // (sigma = 0.5% of a ~900 px tall person = ~4.5 px), well below the error of a left/right label
  // swap (the shoulder/hip width, >= 60 px there) or of an occluded guess (sigma 3% = ~27 px).
  double max_reprojection_px = 20.0;  // triangulation.max_reprojection_px
  bool weight_by_confidence = false;  // triangulation.weight_by_confidence: w_c = c_c instead of 1
  // Whole-view left/right labelling (view_labelling.h, docs/triangulation.md): the views a
  // detector saw mirrored get their left and right joints swapped back before the joints are
  // solved. `mirror`: each BODY_25 joint's mirror image (the keypoint model's "mirror" pairs).
  bool view_labelling = true;  // triangulation.view_labelling
  bool pair_labelling = true;  // then each left/right pair on its own (view_labelling.h step 5)
  bool consensus = true;  // triangulation.consensus: robust, start from the rays' consensus (ConsensusRays)
  std::array<int, kNumJoints> mirror = BuiltinBody25Mirror();
  // Degenerate when lambda_min / lambda_max of the 3x3 normal matrix is below this: two rays
  // closer than ~0.16 degrees, or all rays (nearly) parallel.
  double min_eigen_ratio = 1e-6;
};

// Rays whose origins all lie within this distance (metres) of each other have no baseline:
// IntersectRays reports them degenerate.
constexpr double kMinBaselineM = 1e-6;

// One camera's 2D observation of one joint, already turned into a world ray.
struct RayObservation {
  int camera = -1;                 // index into the camera list
  Eigen::Vector2d pixel{0, 0};     // observed (distorted) pixel
  double confidence = 1.0;
  Eigen::Vector3d origin{0, 0, 0};     // camera centre in world
  Eigen::Vector3d direction{0, 0, 1};  // unit ray direction in world
};

enum class JointStatus { kOk, kTooFewViews, kDegenerate };

struct JointTriangulation {
  JointStatus status = JointStatus::kTooFewViews;
  Eigen::Vector3d point_in_world = Eigen::Vector3d::Constant(std::nan(""));
  int views_used = 0;
  double rms_reprojection_px = std::nan("");
  // kDegenerate because the solution lies behind every camera used (rays that diverge: usually
  // a calibration whose rotations look away from the scene).
  bool behind_cameras = false;
  std::vector<int> rejected_cameras;            // dropped by the robust step, in order
  std::vector<std::pair<int, double>> residuals_px;  // (camera, reprojection error) of the views used
};

// Solves the least-squares ray intersection for the given rays (all used, no rejection).
// Returns false for fewer than 2 rays, a degenerate (near-parallel) configuration, or rays that
// all start at one point (no baseline, kMinBaselineM).
bool IntersectRays(const std::vector<RayObservation>& rays, const std::vector<double>& weights,
                   double min_eigen_ratio, Eigen::Vector3d* point_in_world);

// The midpoint of two rays' closest approach, with the distances along each ray (ta, tb) to it.
// False for (near) parallel rays or an approach behind either camera.
bool ClosestApproach(const RayObservation& a, const RayObservation& b, Eigen::Vector3d* midpoint, double* ta,
                     double* tb);

// f x (distance of X from the ray) / (depth of X along it): the reprojection error in pixels
// without the lens model, for a camera of focal length f (px); infinity behind the camera.
double RayGapPx(double f, const RayObservation& r, const Eigen::Vector3d& X);

// The largest set of rays that agree on one point: for each pair among the (up to) 12 most
// confident rays, the midpoint of their closest approach, and the rays that pass within `px`
// pixels of it (f x distance / depth); the pair with the most such rays, then the smallest sum of
// their gaps, wins. Returns the inliers in their input order (empty when no pair gives 2).
std::vector<RayObservation> ConsensusRays(const std::vector<Camera>& cameras, const std::vector<RayObservation>& rays,
                                          double px);

// Triangulates one joint from its observations (those below min_confidence are ignored). The
// status is kDegenerate, with behind_cameras set, when the solution lies behind every view used.
// Robust (max_reprojection_px > 0): when the least-squares point of all rays leaves a view above
// the bound, the rays are first cut to their consensus (ConsensusRays), then the worst view is
// dropped while one is above the bound.
JointTriangulation TriangulateJoint(const std::vector<Camera>& cameras, std::vector<RayObservation> rays,
                                    const TriangulationOptions& options);

// Builds the ray of one observation.
RayObservation MakeRay(const std::vector<Camera>& cameras, int camera, const Keypoint2D& keypoint);

struct FrameTriangulation {
  Pose pose = MissingPose();
  std::array<JointTriangulation, kNumJoints> joints;
  std::vector<int> flipped_cameras;  // views triangulated with left and right swapped (ascending)
  std::vector<std::pair<int, int>> flipped_pairs;  // (camera, the pair's first BODY_25 joint): one pair swapped after that
};

// Triangulates all 25 joints of one frame from per-camera detections (indexed like `cameras`;
// an empty PersonKeypoints = no detection in that view; keypoints with confidence 0 are absent),
// after the whole-view left/right labelling when options.view_labelling.
FrameTriangulation TriangulateFrame(const std::vector<Camera>& cameras,
                                    const std::vector<PersonKeypoints>& detections,
                                    const TriangulationOptions& options);

}  // namespace sbmpd
