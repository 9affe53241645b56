// A self-contained synthetic capture, made without Blender: the 53-camera studio rig
// (rigs/studio53.json, method.md section 1), a procedural walking BODY_25 skeleton, and its
// projections as OpenPose JSON with seeded Gaussian pixel noise. No occlusion model: that is the
// Blender export's job (blender_scripts/). Used by the main job on a fresh clone, the end-to-end
// tests and the benchmarks.
#pragma once

#include <cstdint>
#include <filesystem>
#include <vector>

#include <Eigen/Core>

#include "core/camera/camera.h"
#include "core/keypoints/openpose_json.h"
#include "core/skeleton/skeleton.h"

namespace sbmpd {

// The studio rig of rigs/studio53.json (as compiled in; laid out like blender_scripts/
// sbmpd_rig.py, see rig_layout.h): 8 towers x 6 cameras on a circle of radius 4.5 m, 5 overhead
// cameras, 2048x2048, 56 degrees across; the same centres, orientations and names (cam_00 ..
// cam_52) as the Blender export. Distortion zero unless `distorted` (then small, realistic k1, k2,
// p1, p2, k3 per camera, the same for a camera whatever `num_cameras`). `num_cameras` < 53 keeps
// the rig file's --cameras subset (RigSubsetIndices), as the Blender export does.
std::vector<Camera> MakeStudioRig(bool distorted = false, int num_cameras = 53);

// A walk on a circle of radius 0.8 m at ~1.1 m/s (30 fps), with a standing phase of
// `stand_frames` at the start; joint positions in world metres, Z up.
std::vector<Pose> MakeWalkingSkeleton(int frames, int stand_frames = 0, double yaw = 0.0);

// The same walk on another path and body: a circle of `radius` about `centre`, walked
// counter-clockwise (direction +1) or clockwise (-1) from the angle `yaw`, the body scaled by
// `scale` about the point under the pelvis (heights from the floor). The defaults are
// MakeWalkingSkeleton's walk, to the bit.
struct WalkPath {
  double radius = 0.8;
  double direction = 1.0;
  double yaw = 0.0;
  double scale = 1.0;
  Eigen::Vector2d centre = Eigen::Vector2d::Zero();
};
std::vector<Pose> MakeWalkingSkeleton(int frames, int stand_frames, const WalkPath& path);

// The performers of `sbmpd synth --people N` (N = 1..3): concentric circles of 0.8, 1.25 and 1.7 m
// walked in turn counter-clockwise, clockwise, counter-clockwise (so each passes the next 0.45 m
// apart, hip to hip, twice a lap), bodies scaled 1, 0.92 and 1.08, starting `yaw`, `yaw` + 2 and `yaw` + 4 rad
// round. Performer 1 is MakeWalkingSkeleton's walk.
std::vector<std::vector<Pose>> MakeCrowd(int people, int frames, int stand_frames, double yaw);

// Projects a pose into every camera: confidence 0.9 inside the image, 0 (and 0,0) outside or
// behind. Pixel noise N(0, sigma_px) from one seeded generator per camera (deterministic).
std::vector<PersonKeypoints> ProjectPose(const std::vector<Camera>& cameras, const Pose& pose,
                                         double sigma_px, uint64_t seed, int64_t frame);

// Writes DIR/calibration.toml, DIR/keypoints/<cam>/<cam>_<frame:012d>_keypoints.json and
// DIR/landmarks.csv (the true skeleton), each file atomically.
void WriteSyntheticCapture(const std::filesystem::path& dir, const std::vector<Camera>& cameras,
                           const std::vector<Pose>& poses, double sigma_px, uint64_t seed);

// Several performers in one capture (issue 26): each view's JSON lists every performer it sees
// (any joint inside the image), in an order shuffled per view and frame as a detector's is, each
// with its own noise; DIR/landmarks_<k>.csv is performer k's truth (k = 1..N) and DIR/landmarks.csv
// performer 1's. One performer writes exactly WriteSyntheticCapture's files (and landmarks_1.csv).
// No occlusion: that is the Blender export's job.
void WriteSyntheticCrowd(const std::filesystem::path& dir, const std::vector<Camera>& cameras,
                         const std::vector<std::vector<Pose>>& performers, double sigma_px, uint64_t seed);

}  // namespace sbmpd
