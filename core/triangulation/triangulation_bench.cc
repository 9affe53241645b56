// Triangulation speed at 53 cameras: the library (multithreaded, simdjson) beside a naive
// single-threaded reference (nlohmann-json, cv::undistortPoints per point, dynamic Eigen solve)
// in the same run. Run: build/sbmpd_bench --benchmark_filter=Triangulat
#include <benchmark/benchmark.h>

#include <unistd.h>

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <map>
#include <random>
#include <sstream>

#include <nlohmann/json.hpp>
#include <opencv2/calib3d.hpp>

#include "core/io/parallel.h"
#include "core/keypoints/keypoint_model.h"
#include "core/keypoints/keypoint_folder.h"
#include "core/synthetic/synthetic.h"
#include "core/triangulation/sequence.h"

namespace sbmpd {
namespace {

constexpr int kFrames = 240;

struct Fixture {
  std::vector<Camera> cams = MakeStudioRig(true);
  std::vector<Pose> poses = MakeWalkingSkeleton(kFrames, 20);
  std::vector<std::vector<PersonKeypoints>> detections;
  std::filesystem::path dir;
  Fixture() {
    for (int f = 0; f < kFrames; ++f) detections.push_back(ProjectPose(cams, poses[static_cast<size_t>(f)], 2.0, 1, f));
    dir = std::filesystem::temp_directory_path() / ("sbmpd_bench_" + std::to_string(::getpid()));
    std::filesystem::remove_all(dir);
    WriteSyntheticCapture(dir, cams, poses, 2.0, 1);
  }
  ~Fixture() { std::filesystem::remove_all(dir); }
};

Fixture& Get() {
  static Fixture f;
  return f;
}

// ---- naive reference ----
Eigen::Vector3d NaiveJoint(const std::vector<Camera>& cams, const std::vector<int>& cam_ids,
                           const std::vector<Eigen::Vector2d>& pixels, bool* ok) {
  Eigen::MatrixXd A = Eigen::MatrixXd::Zero(3, 3);
  Eigen::VectorXd b = Eigen::VectorXd::Zero(3);
  for (size_t i = 0; i < cam_ids.size(); ++i) {
    const Camera& c = cams[static_cast<size_t>(cam_ids[i])];
    cv::Mat K(3, 3, CV_64F), d(1, 5, CV_64F);
    for (int r = 0; r < 3; ++r) for (int k = 0; k < 3; ++k) K.at<double>(r, k) = c.K(r, k);
    for (int k = 0; k < 5; ++k) d.at<double>(0, k) = c.dist[static_cast<size_t>(k)];
    std::vector<cv::Point2d> in = {{pixels[i].x(), pixels[i].y()}}, out;
    cv::undistortPoints(in, out, K, d);
    Eigen::VectorXd dir = c.cam_from_world_R.transpose() * Eigen::Vector3d(out[0].x, out[0].y, 1.0);
    dir.normalize();
    Eigen::MatrixXd P = Eigen::MatrixXd::Identity(3, 3) - dir * dir.transpose();
    A += P;
    b += P * c.CenterInWorld();
  }
  *ok = cam_ids.size() >= 2;
  return A.fullPivLu().solve(b);
}

Pose NaiveFrame(const std::vector<Camera>& cams, const std::vector<PersonKeypoints>& det) {
  Pose pose = MissingPose();
  for (int j = 0; j < kNumJoints; ++j) {
    std::vector<int> ids;
    std::vector<Eigen::Vector2d> px;
    for (size_t c = 0; c < det.size(); ++c) {
      if (det[c].size() > static_cast<size_t>(j) && det[c][static_cast<size_t>(j)].confidence >= 0.3) {
        ids.push_back(static_cast<int>(c));
        px.push_back(det[c][static_cast<size_t>(j)].pixel);
      }
    }
    bool ok = false;
    const Eigen::Vector3d X = NaiveJoint(cams, ids, px, &ok);
    if (ok) pose[j] = X;
  }
  return pose;
}

std::vector<PersonKeypoints> NaiveLoad(const KeypointFolder& folder, size_t ncam, size_t pos) {
  std::vector<PersonKeypoints> out(ncam);
  for (const auto& v : folder.views) {
    std::ifstream in(v.files[pos].second);
    std::stringstream ss;
    ss << in.rdbuf();
    const auto j = nlohmann::json::parse(ss.str());
    const auto& people = j["people"];
    if (people.empty()) continue;
    const auto& kp = people[0]["pose_keypoints_2d"];
    PersonKeypoints p(25);
    for (size_t k = 0; k < 25; ++k) p[k] = {Eigen::Vector2d(kp[3 * k].get<double>(), kp[3 * k + 1].get<double>()), kp[3 * k + 2].get<double>()};
    out[static_cast<size_t>(v.camera_index)] = p;
  }
  return out;
}

// ---- benchmarks ----
void BM_TriangulateObservations_Naive1T(benchmark::State& state) {
  auto& fx = Get();
  for (auto _ : state) {
    for (int f = 0; f < kFrames; ++f) benchmark::DoNotOptimize(NaiveFrame(fx.cams, fx.detections[static_cast<size_t>(f)]));
  }
  state.counters["frames/s"] = benchmark::Counter(static_cast<double>(kFrames) * state.iterations(), benchmark::Counter::kIsRate);
}

void BM_TriangulateObservations_Library(benchmark::State& state) {
  auto& fx = Get();
  TriangulationOptions opt;
  auto load = [&](size_t f) { return fx.detections[f]; };
  std::vector<long long> frames(kFrames);
  for (int f = 0; f < kFrames; ++f) frames[static_cast<size_t>(f)] = f;
  for (auto _ : state) benchmark::DoNotOptimize(TriangulateSequence(fx.cams, frames, load, opt));
  state.counters["frames/s"] = benchmark::Counter(static_cast<double>(kFrames) * state.iterations(), benchmark::Counter::kIsRate);
}

void BM_TriangulateJsonOnDisk_Naive1T(benchmark::State& state) {
  auto& fx = Get();
  const KeypointFolder folder = ScanKeypointFolder(fx.dir / "keypoints", fx.cams);
  for (auto _ : state) {
    for (size_t f = 0; f < folder.frame_numbers.size(); ++f) {
      benchmark::DoNotOptimize(NaiveFrame(fx.cams, NaiveLoad(folder, fx.cams.size(), f)));
    }
  }
  state.counters["frames/s"] = benchmark::Counter(static_cast<double>(kFrames) * state.iterations(), benchmark::Counter::kIsRate);
}

void BM_TriangulateJsonOnDisk_Library(benchmark::State& state) {
  auto& fx = Get();
  TriangulationOptions opt;
  for (auto _ : state) {
    // Scanning the folder is part of the work from disk.
    const KeypointFolder folder = ScanKeypointFolder(fx.dir / "keypoints", fx.cams);
    benchmark::DoNotOptimize(TriangulateKeypointFolder(fx.cams, folder, opt));
  }
  state.counters["frames/s"] = benchmark::Counter(static_cast<double>(kFrames) * state.iterations(), benchmark::Counter::kIsRate);
}

// One frame at a time on one thread, 53 cameras, the view labelling off and on, on the same
// detections: clean (state.range(0) = 0) or with that percentage of each frame's views mirrored.
// The labelling's cost per frame is the ratio of the two (docs/triangulation.md).
const std::vector<std::vector<PersonKeypoints>>& MirroredDetections(int percent) {
  static std::map<int, std::vector<std::vector<PersonKeypoints>>> cache;
  auto& out = cache[percent];
  if (!out.empty()) return out;
  const auto& fx = Get();
  const auto& m = BuiltinBody25Mirror();
  std::mt19937 rng(static_cast<unsigned>(percent) + 1);
  for (const auto& frame : fx.detections) {
    auto views = frame;
    std::vector<size_t> order(views.size());
    for (size_t c = 0; c < order.size(); ++c) order[c] = c;
    std::shuffle(order.begin(), order.end(), rng);
    for (size_t i = 0; i < order.size() * static_cast<size_t>(percent) / 100; ++i) {
      PersonKeypoints& p = views[order[i]];
      const PersonKeypoints q = p;
      for (size_t j = 0; j < p.size(); ++j) p[j] = q[static_cast<size_t>(m[j])];
    }
    out.push_back(std::move(views));
  }
  return out;
}

void TriangulateFrames1T(benchmark::State& state, bool labelling) {
  auto& fx = Get();
  const auto& det = MirroredDetections(static_cast<int>(state.range(0)));
  TriangulationOptions opt;
  opt.view_labelling = labelling;
  for (auto _ : state) {
    for (const auto& views : det) benchmark::DoNotOptimize(TriangulateFrame(fx.cams, views, opt));
  }
  state.counters["frames/s"] = benchmark::Counter(static_cast<double>(det.size()) * state.iterations(), benchmark::Counter::kIsRate);
}

void BM_TriangulateFrame1T_Plain(benchmark::State& state) { TriangulateFrames1T(state, false); }
void BM_TriangulateFrame1T_ViewLabelling(benchmark::State& state) { TriangulateFrames1T(state, true); }

BENCHMARK(BM_TriangulateFrame1T_Plain)->Arg(0)->Arg(25)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(BM_TriangulateFrame1T_ViewLabelling)->Arg(0)->Arg(25)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(BM_TriangulateObservations_Naive1T)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(BM_TriangulateObservations_Library)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(BM_TriangulateJsonOnDisk_Naive1T)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(BM_TriangulateJsonOnDisk_Library)->Unit(benchmark::kMillisecond)->UseRealTime();

}  // namespace
}  // namespace sbmpd
