#include "core/synthetic/synthetic.h"

#include <cmath>
#include <cstdio>
#include <string>
#include <utility>

#include "core/camera/calibration.h"
#include "core/io/atomic_file.h"
#include "core/io/error.h"
#include "core/io/parallel.h"
#include "core/synthetic/rig_layout.h"

namespace sbmpd {
namespace {

constexpr double kPi = 3.14159265358979323846;

// SplitMix64: a tiny, portable, seedable generator (byte-identical outputs on every platform).
struct SplitMix64 {
  uint64_t state;
  uint64_t Next() {
    uint64_t z = (state += 0x9e3779b97f4a7c15ULL);
    z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ULL;
    z = (z ^ (z >> 27)) * 0x94d049bb133111ebULL;
    return z ^ (z >> 31);
  }
  double Uniform() { return (Next() >> 11) * (1.0 / 9007199254740992.0); }
  double Gaussian() {  // Box-Muller
    const double u1 = 1.0 - Uniform(), u2 = Uniform();
    return std::sqrt(-2.0 * std::log(u1)) * std::cos(2.0 * kPi * u2);
  }
};

}  // namespace

std::vector<Camera> MakeStudioRig(bool distorted, int num_cameras) {
  std::vector<Camera> cams = StudioRigLayout().cameras;
  if (distorted) {
    SplitMix64 rng{12345};
    for (auto& c : cams) {
      c.dist = {-0.08 + 0.04 * rng.Uniform(), 0.02 * rng.Uniform(), 0.001 * (rng.Uniform() - 0.5),
                0.001 * (rng.Uniform() - 0.5), 0.002 * rng.Uniform()};
    }
  }
  std::vector<Camera> subset;
  for (int i : RigSubsetIndices(StudioRigLayout(), num_cameras)) subset.push_back(cams[static_cast<size_t>(i)]);
  return subset;
}

std::vector<Pose> MakeWalkingSkeleton(int frames, int stand_frames, double yaw) {
  WalkPath path;
  path.yaw = yaw;
  return MakeWalkingSkeleton(frames, stand_frames, path);
}

std::vector<Pose> MakeWalkingSkeleton(int frames, int stand_frames, const WalkPath& path) {
  std::vector<Pose> poses;
  const double fps = 30.0, speed = path.direction * 1.1, path_r = path.radius, stride_hz = 0.9;
  const double yaw = path.yaw;
  const bool moved = path.centre.x() != 0 || path.centre.y() != 0;
  double phase_time = 0;
  for (int f = 0; f < frames; ++f) {
    const bool walking = f >= stand_frames;
    const double t = walking ? (f - stand_frames) / fps : 0.0;
    phase_time = t;
    const double ang = speed * t / path_r + yaw;
    Eigen::Vector3d root(path_r * std::cos(ang), path_r * std::sin(ang), 0);
    if (moved) root.head<2>() += path.centre;
    const Eigen::Vector3d fwd = path.direction * Eigen::Vector3d(-std::sin(ang), std::cos(ang), 0);
    const Eigen::Vector3d up(0, 0, 1);
    const Eigen::Vector3d left = up.cross(fwd);
    const double ph = 2 * kPi * stride_hz * phase_time;
    const double amp = walking ? 1.0 : 0.0;
    const double swing = 0.45 * amp * std::sin(ph);      // leg swing (rad)
    const double knee = 0.35 * amp * std::max(0.0, std::sin(ph + 1.2));
    const double arm = 0.35 * amp * std::sin(ph);
    const double pelvis_h = 0.95 + 0.02 * amp * std::cos(2 * ph);
    auto P = [&](double f_, double l_, double u_) { return Eigen::Vector3d(root + f_ * fwd + l_ * left + u_ * up); };
    Pose p;
    const double thigh = 0.45, shin = 0.43, upper = 0.30, fore = 0.27;
    auto leg = [&](double side, double sw, double kn, int hip_i, int knee_i, int ankle_i, int big, int small, int heel) {
      const double hx = 0.0, hl = side * 0.10, hz = pelvis_h - 0.03;
      const Eigen::Vector3d hip = P(hx, hl, hz);
      const Eigen::Vector3d k = hip + thigh * (std::sin(sw) * fwd - std::cos(sw) * up);
      const double sa = sw - kn;
      const Eigen::Vector3d a = k + shin * (std::sin(sa) * fwd - std::cos(sa) * up);
      p[hip_i] = hip; p[knee_i] = k; p[ankle_i] = a;
      p[big] = a + 0.16 * fwd + side * 0.03 * left - 0.06 * up;
      p[small] = a + 0.14 * fwd + side * 0.07 * left - 0.06 * up;
      p[heel] = a - 0.05 * fwd - 0.07 * up;
    };
    leg(-1, swing, knee, 9, 10, 11, 22, 23, 24);    // right
    leg(+1, -swing, 0.35 * amp * std::max(0.0, std::sin(ph + kPi + 1.2)), 12, 13, 14, 19, 20, 21);  // left
    p[8] = 0.5 * (p[9] + p[12]);
    const double neck_h = pelvis_h + 0.52;
    p[1] = P(0.02, 0, neck_h);
    auto armf = [&](double side, double sw, int sh, int el, int wr) {
      const Eigen::Vector3d s = P(0.0, side * 0.19, neck_h - 0.02);
      const Eigen::Vector3d e = s + upper * (std::sin(sw) * fwd - std::cos(sw) * up);
      const double fa = sw + 0.25;
      p[sh] = s; p[el] = e; p[wr] = e + fore * (std::sin(fa) * fwd - std::cos(fa) * up);
    };
    armf(-1, -arm, 2, 3, 4);
    armf(+1, arm, 5, 6, 7);
    p[0] = P(0.10, 0, neck_h + 0.17);
    p[15] = P(0.08, -0.035, neck_h + 0.21);
    p[16] = P(0.08, 0.035, neck_h + 0.21);
    p[17] = P(0.0, -0.075, neck_h + 0.19);
    p[18] = P(0.0, 0.075, neck_h + 0.19);
    if (path.scale != 1.0) {
      for (auto& v : p) {
        v.head<2>() = root.head<2>() + path.scale * (v.head<2>() - root.head<2>());
        v.z() *= path.scale;
      }
    }
    poses.push_back(p);
  }
  return poses;
}

std::vector<std::vector<Pose>> MakeCrowd(int people, int frames, int stand_frames, double yaw) {
  if (people < 1 || people > 3) throw Error("synthetic crowd", "1 to 3 performers, not " + std::to_string(people));
  const double radius[] = {0.8, 1.25, 1.7}, direction[] = {1.0, -1.0, 1.0}, scale[] = {1.0, 0.92, 1.08};
  std::vector<std::vector<Pose>> out;
  for (int k = 0; k < people; ++k) {
    WalkPath path;
    path.radius = radius[k];
    path.direction = direction[k];
    path.scale = scale[k];
    path.yaw = yaw + 2.0 * k;
    out.push_back(MakeWalkingSkeleton(frames, stand_frames, path));
  }
  return out;
}

std::vector<PersonKeypoints> ProjectPose(const std::vector<Camera>& cameras, const Pose& pose,
                                         double sigma_px, uint64_t seed, int64_t frame) {
  std::vector<PersonKeypoints> out(cameras.size(), PersonKeypoints(kNumJoints));
  for (size_t c = 0; c < cameras.size(); ++c) {
    SplitMix64 rng{seed * 0x100000001b3ULL ^ (c + 1) * 0x9e3779b97f4a7c15ULL ^ static_cast<uint64_t>(frame) * 0xc2b2ae3d27d4eb4fULL};
    for (int j = 0; j < kNumJoints; ++j) {
      Keypoint2D& k = out[c][static_cast<size_t>(j)];
      Eigen::Vector2d px;
      const double nx = rng.Gaussian(), ny = rng.Gaussian();
      if (!JointPresent(pose, j) || !ProjectToPixel(cameras[c], pose[j], &px)) continue;
      px += sigma_px * Eigen::Vector2d(nx, ny);
      if (px.x() < 0 || px.y() < 0 || px.x() > cameras[c].width - 1 || px.y() > cameras[c].height - 1) continue;
      k.pixel = px;
      k.confidence = 0.9;
    }
  }
  return out;
}

void WriteSyntheticCapture(const std::filesystem::path& dir, const std::vector<Camera>& cameras,
                           const std::vector<Pose>& poses, double sigma_px, uint64_t seed) {
  namespace fs = std::filesystem;
  fs::create_directories(dir / "keypoints");
  WriteCalibrationToml(dir / "calibration.toml", cameras);
  for (const auto& c : cameras) fs::create_directories(dir / "keypoints" / c.name);
  ParallelFor(0, static_cast<int64_t>(poses.size()), [&](int64_t f) {
    const auto views = ProjectPose(cameras, poses[static_cast<size_t>(f)], sigma_px, seed, f);
    for (size_t c = 0; c < cameras.size(); ++c) {
      char name[64];
      std::snprintf(name, sizeof name, "_%012lld_keypoints.json", static_cast<long long>(f));
      WriteFileAtomic(dir / "keypoints" / cameras[c].name / (cameras[c].name + name), EncodeOpenPoseJson({views[c]}));
    }
  }, 4);
  SkeletonSequence truth;
  truth.poses = poses;
  for (size_t f = 0; f < poses.size(); ++f) truth.frame_numbers.push_back(static_cast<long long>(f));
  WriteSkeletonCsv(dir / "landmarks.csv", truth);
}

void WriteSyntheticCrowd(const std::filesystem::path& dir, const std::vector<Camera>& cameras,
                         const std::vector<std::vector<Pose>>& performers, double sigma_px, uint64_t seed) {
  namespace fs = std::filesystem;
  if (performers.empty()) throw Error("synthetic crowd", "no performer");
  const size_t frames = performers[0].size();
  for (const auto& p : performers)
    if (p.size() != frames) throw Error("synthetic crowd", "the performers' frame counts differ");
  if (performers.size() == 1) {
    WriteSyntheticCapture(dir, cameras, performers[0], sigma_px, seed);
  } else {
    fs::create_directories(dir / "keypoints");
    WriteCalibrationToml(dir / "calibration.toml", cameras);
    for (const auto& c : cameras) fs::create_directories(dir / "keypoints" / c.name);
    ParallelFor(0, static_cast<int64_t>(frames), [&](int64_t f) {
      std::vector<std::vector<PersonKeypoints>> views(performers.size());
      for (size_t k = 0; k < performers.size(); ++k)
        views[k] = ProjectPose(cameras, performers[k][static_cast<size_t>(f)], sigma_px, seed + 7919 * k, f);
      for (size_t c = 0; c < cameras.size(); ++c) {
        std::vector<PersonKeypoints> seen;
        for (size_t k = 0; k < performers.size(); ++k) {
          bool any = false;
          for (const Keypoint2D& kp : views[k][c]) any = any || kp.confidence > 0;
          if (any) seen.push_back(views[k][c]);
        }
        // A detector lists people in no particular order: a Fisher-Yates shuffle per view and frame.
        SplitMix64 rng{seed ^ (c + 1) * 0x94d049bb133111ebULL ^ static_cast<uint64_t>(f) * 0xbf58476d1ce4e5b9ULL};
        for (size_t i = seen.size(); i > 1; --i) std::swap(seen[i - 1], seen[rng.Next() % i]);
        char name[64];
        std::snprintf(name, sizeof name, "_%012lld_keypoints.json", static_cast<long long>(f));
        WriteFileAtomic(dir / "keypoints" / cameras[c].name / (cameras[c].name + name), EncodeOpenPoseJson(seen));
      }
    }, 4);
    SkeletonSequence first;
    first.poses = performers[0];
    for (size_t f = 0; f < frames; ++f) first.frame_numbers.push_back(static_cast<long long>(f));
    WriteSkeletonCsv(dir / "landmarks.csv", first);
  }
  for (size_t k = 0; k < performers.size(); ++k) {
    SkeletonSequence truth;
    truth.poses = performers[k];
    for (size_t f = 0; f < frames; ++f) truth.frame_numbers.push_back(static_cast<long long>(f));
    WriteSkeletonCsv(dir / ("landmarks_" + std::to_string(k + 1) + ".csv"), truth);
  }
}

}  // namespace sbmpd
