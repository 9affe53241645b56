// Writes the fuzz seed corpora: files the project itself generates, one folder per target
// (tests/fuzz/CMakeLists.txt runs it). Usage: sbmpd_fuzz_seeds OUT_DIR
#include <cstring>
#include <filesystem>
#include <iostream>

#define TINYGLTF_NO_STB_IMAGE
#define TINYGLTF_NO_STB_IMAGE_WRITE
#include <tiny_gltf.h>

#include "core/camera/calibration.h"
#include "core/io/atomic_file.h"
#include "core/io/npy.h"
#include "core/keypoints/keypoint_model.h"
#include "core/keypoints/openpose_json.h"
#include "core/matching/composition.h"
#include "core/matching/playlist.h"
#include "core/skeleton/skeleton.h"
#include "core/skeleton/trc.h"
#include "core/synthetic/synthetic.h"

namespace fs = std::filesystem;
using namespace sbmpd;

namespace {

// Appends floats to buffer 0 with a view and an accessor; returns the accessor.
int AddFloats(tinygltf::Model* m, const std::vector<float>& v, int type, int count) {
  auto& buf = m->buffers[0].data;
  const size_t offset = buf.size();
  buf.resize(offset + v.size() * 4);
  std::memcpy(buf.data() + offset, v.data(), v.size() * 4);
  tinygltf::BufferView view;
  view.buffer = 0;
  view.byteOffset = offset;
  view.byteLength = v.size() * 4;
  m->bufferViews.push_back(view);
  tinygltf::Accessor a;
  a.bufferView = static_cast<int>(m->bufferViews.size()) - 1;
  a.componentType = TINYGLTF_COMPONENT_TYPE_FLOAT;
  a.type = type;
  a.count = count;
  if (type == TINYGLTF_TYPE_SCALAR) a.minValues = {0}, a.maxValues = {1};
  if (type == TINYGLTF_TYPE_VEC3) a.minValues = {-10, -10, -10}, a.maxValues = {10, 10, 10};
  m->accessors.push_back(a);
  return static_cast<int>(m->accessors.size()) - 1;
}

// A two-joint skinned, animated avatar (as core/groundtruth/gltf_skin_test.cc).
void WriteTinyGlb(const fs::path& path) {
  tinygltf::Model m;
  m.asset.version = "2.0";
  m.buffers.resize(1);
  tinygltf::Node root, child, body;
  root.children = {1};
  child.translation = {0, 1, 0};
  body.mesh = 0;
  body.skin = 0;
  m.nodes = {root, child, body};
  tinygltf::Primitive prim;
  prim.attributes = {{"POSITION", AddFloats(&m, {0.5f, 0, 0, 0, 2, 0}, TINYGLTF_TYPE_VEC3, 2)},
                     {"JOINTS_0", AddFloats(&m, {0, 0, 0, 0, 1, 0, 0, 0}, TINYGLTF_TYPE_VEC4, 2)},
                     {"WEIGHTS_0", AddFloats(&m, {1, 0, 0, 0, 1, 0, 0, 0}, TINYGLTF_TYPE_VEC4, 2)}};
  prim.mode = TINYGLTF_MODE_POINTS;
  tinygltf::Mesh mesh;
  mesh.primitives = {prim};
  m.meshes = {mesh};
  tinygltf::Skin skin;
  skin.joints = {0, 1};
  m.skins = {skin};
  tinygltf::AnimationSampler s;
  s.input = AddFloats(&m, {0, 1}, TINYGLTF_TYPE_SCALAR, 2);
  s.output = AddFloats(&m, {0, 0, 0, 1, 0, 0}, TINYGLTF_TYPE_VEC3, 2);
  s.interpolation = "LINEAR";
  tinygltf::AnimationChannel c;
  c.sampler = 0;
  c.target_node = 0;
  c.target_path = "translation";
  tinygltf::Animation anim;
  anim.samplers = {s};
  anim.channels = {c};
  m.animations = {anim};
  tinygltf::Scene scene;
  scene.nodes = {0, 2};
  m.scenes = {scene};
  m.defaultScene = 0;
  tinygltf::TinyGLTF writer;
  writer.WriteGltfSceneToFile(&m, path.string(), true, true, false, true);
}

}  // namespace

int main(int argc, char** argv) {
  if (argc != 2) {
    std::cerr << "usage: sbmpd_fuzz_seeds OUT_DIR\n";
    return 2;
  }
  const fs::path out = argv[1];
  for (const char* t : {"calibration", "openpose", "keypoint_models", "skeleton_csv", "trc", "npy", "glb", "clip_set",
                        "playlist", "script"})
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
  WriteTinyGlb(out / "glb" / "avatar.glb");
  WriteFileAtomic(out / "clip_set" / "set.json",
                  R"({"fps": 30, "clips": [{"name": "a", "frames": 40, "labels": {"walk": [[5, 30]], "stop": [30, 39]}},)"
                  R"( {"name": "b", "frames": 20, "fps": 25}]})");
  ClipSet set;
  Clip c;
  c.name = "sws";
  c.frames = 100;
  c.fps = 10;
  c.labels["start"] = {{0, 29}};
  c.labels["walk"] = {{30, 69}};
  c.labels["stop"] = {{70, 99}};
  set.clips.push_back(c);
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
  std::cout << "fuzz seeds written to " << out.string() << "\n";
  return 0;
}
