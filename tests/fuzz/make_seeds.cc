// Writes the fuzz seed corpora: files the project itself generates, one folder per target
// (tests/fuzz/CMakeLists.txt runs it). Usage: sbmpd_fuzz_seeds OUT_DIR
#include <cstring>
#include <filesystem>
#include <iostream>

#include "core/camera/calibration.h"
#include "core/groundtruth/test_glb.h"
#include "core/io/atomic_file.h"
#include "core/io/npy.h"
#include "core/keypoints/keypoint_model.h"
#include "core/keypoints/openpose_json.h"
#include "core/matching/composition.h"
#include "core/matching/playlist.h"
#include "core/matching/test_clips.h"
#include "core/skeleton/skeleton.h"
#include "core/skeleton/trc.h"
#include "core/synthetic/synthetic.h"

namespace fs = std::filesystem;
using namespace sbmpd;

int main(int argc, char** argv) {
  if (argc != 2) {
    std::cerr << "usage: sbmpd_fuzz_seeds OUT_DIR\n";
    return 2;
  }
  const fs::path out = argv[1];
  for (const char* t : {"calibration", "openpose", "keypoint_models", "skeleton_csv", "trc", "npy", "glb", "clip_set",
                        "playlist", "script", "library"})
    fs::create_directories(out / t);
  const std::vector<Camera> rig = MakeStudioRig(true, 3);
  WriteCalibrationToml(out / "calibration" / "rig3.toml", rig);
  const std::vector<Pose> walk = MakeWalkingSkeleton(4, 1);
  const auto people = ProjectPose(rig, walk[0], 1.0, 7, 0);
  WriteFileAtomic(out / "openpose" / "one_person.json", EncodeOpenPoseJson({people[0]}));
  WriteFileAtomic(out / "openpose" / "two_people.json", EncodeOpenPoseJson({people[0], people[1]}));
  WriteFileAtomic(out / "keypoint_models" / "models.json", std::string(EmbeddedKeypointModelsJson()));
  SkeletonSequence seq;
  seq.poses = walk;
  for (size_t f = 0; f < walk.size(); ++f) seq.frame_numbers.push_back(static_cast<long long>(f));
  seq.poses[1][3] = Eigen::Vector3d::Constant(std::nan(""));
  WriteSkeletonCsv(out / "skeleton_csv" / "walk.csv", seq);
  WriteTrc(out / "trc" / "walk.trc", seq, 30);
  MatrixRM m(3, 2);
  m << 0, 1, 2, std::nan(""), 4, 5;
  WriteNpyMatrix(out / "npy" / "f8.npy", m);
  WriteNpyMatrix(out / "npy" / "f4.npy", m, true);
  if (!WriteTwoBoneGlb(out / "glb" / "avatar.glb")) return 1;
  WriteFileAtomic(out / "clip_set" / "set.json",
                  R"({"fps": 30, "clips": [{"name": "a", "frames": 40, "labels": {"walk": [[5, 30]], "stop": [30, 39]}},)"
                  R"( {"name": "b", "frames": 20, "fps": 25}]})");
  const ClipSet set = StartWalkStop();
  ClipCut loop;
  loop.from_clip = loop.to_clip = 0;
  loop.from_frame = 65;
  loop.to_frame = 34;
  loop.cost = 0.1;
  const std::string script = "start -> walk(>=5s) -> stop";
  WriteFileAtomic(out / "playlist" / "playlist.json", PlaylistJson(Compose(set, {loop}, ParseScript(script), {}, script)));
  WriteFileAtomic(out / "script" / "text.txt", "start -> walk(>=1s, <=90f) -> idle(2s..4s) # comment\n-> stop(=3f)\n");
  WriteFileAtomic(out / "script" / "json.json",
                  R"({"steps": [{"name": "start"}, {"name": "walk", "min_s": 1, "max_frames": 60}, {"name": "stop"}]})");
  // The library target's edits ([op][length][bytes], tests/fuzz/fuzz_targets.cc): the damaged rows of
  // issue 25 (labels out of the take, a pair cut short, a maximum of 1e300, a duplicated minimum).
  const auto edit = [](uint8_t op, const std::string& bytes) {
    return std::string(1, static_cast<char>(op)) + std::string(1, static_cast<char>(bytes.size())) + bytes;
  };
  double big = 1e300;
  WriteFileAtomic(out / "library" / "none.bin", std::string());
  WriteFileAtomic(out / "library" / "labels.bin", edit(0, R"({"walk": [[60, 10]]})") + edit(11, R"({"stop": [[1]]})"));
  WriteFileAtomic(out / "library" / "max.bin", edit(6, std::string(reinterpret_cast<const char*>(&big), 8)));
  WriteFileAtomic(out / "library" / "meta.bin", edit(4, R"({"window_m": true})") + edit(10, "2"));
  std::cout << "fuzz seeds written to " << out.string() << "\n";
  return 0;
}
