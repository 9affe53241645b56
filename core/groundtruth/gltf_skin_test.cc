#include "core/groundtruth/gltf_skin.h"

#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>

#include <Eigen/Core>
#include <gtest/gtest.h>
#include <unistd.h>

#define TINYGLTF_NO_STB_IMAGE
#define TINYGLTF_NO_STB_IMAGE_WRITE
#include <tiny_gltf.h>

#include "core/io/error.h"

namespace sbmpd {
namespace {

namespace fs = std::filesystem;

// Appends floats to buffer 0 and adds a view + accessor for them; returns the accessor index.
int AddFloats(tinygltf::Model* m, const std::vector<float>& v, int type, int count) {
  auto& buf = m->buffers[0].data;
  while (buf.size() % 4) buf.push_back(0);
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
  if (type == TINYGLTF_TYPE_SCALAR) {  // NaN-free min/max, so that a file with NaN keys still loads
    double lo = 0, hi = 0;
    for (float x : v) lo = std::fmin(lo, x), hi = std::fmax(hi, x);
    a.minValues = {lo};
    a.maxValues = {hi};
  }
  if (type == TINYGLTF_TYPE_VEC3) {  // POSITION needs min/max
    a.minValues = {-10, -10, -10};
    a.maxValues = {10, 10, 10};
  }
  m->accessors.push_back(a);
  return static_cast<int>(m->accessors.size()) - 1;
}

// Two joints: root at the origin, child 1 m up (glTF +Y). Three vertices: on the root (weight
// root), 1 m above the child (weight child), half-half. Animation over 1 s: root translates
// (0,0,0) -> (1,0,0), child rotates 0 -> 90 degrees about glTF +Z, both LINEAR.
void WriteTwoBoneGlb(const fs::path& path, const std::vector<float>& key_times = {0, 1}) {
  tinygltf::Model m;
  m.asset.version = "2.0";
  m.buffers.resize(1);
  tinygltf::Node root, child, mesh_node;
  root.name = "root";
  root.children = {1};
  child.name = "child";
  child.translation = {0, 1, 0};
  mesh_node.name = "body";
  mesh_node.mesh = 0;
  mesh_node.skin = 0;
  m.nodes = {root, child, mesh_node};
  const int pos = AddFloats(&m, {0.5f, 0, 0, 0, 2, 0, 0.25f, 1.5f, 0}, TINYGLTF_TYPE_VEC3, 3);
  const int joints = AddFloats(&m, {0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0, 0}, TINYGLTF_TYPE_VEC4, 3);
  const int weights = AddFloats(&m, {1, 0, 0, 0, 1, 0, 0, 0, 0.5f, 0.5f, 0, 0}, TINYGLTF_TYPE_VEC4, 3);
  const int ibm = AddFloats(&m, {1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1,     // root: identity
                                 1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0, 0, -1, 0, 1},  // child: T(0,-1,0), column-major
                            TINYGLTF_TYPE_MAT4, 2);
  tinygltf::Primitive prim;
  prim.attributes = {{"POSITION", pos}, {"JOINTS_0", joints}, {"WEIGHTS_0", weights}};
  prim.mode = TINYGLTF_MODE_POINTS;
  tinygltf::Mesh mesh;
  mesh.name = "body";
  mesh.primitives = {prim};
  m.meshes = {mesh};
  tinygltf::Skin skin;
  skin.joints = {0, 1};
  skin.inverseBindMatrices = ibm;
  m.skins = {skin};
  const float s45 = static_cast<float>(std::sin(M_PI / 4));
  const int times = AddFloats(&m, key_times, TINYGLTF_TYPE_SCALAR, 2);
  const int trans = AddFloats(&m, {0, 0, 0, 1, 0, 0}, TINYGLTF_TYPE_VEC3, 2);
  const int rot = AddFloats(&m, {0, 0, 0, 1, 0, 0, s45, s45}, TINYGLTF_TYPE_VEC4, 2);
  tinygltf::Animation anim;
  anim.name = "take";
  tinygltf::AnimationSampler st, sr;
  st.input = times;
  st.output = trans;
  st.interpolation = "LINEAR";
  sr.input = times;
  sr.output = rot;
  sr.interpolation = "LINEAR";
  anim.samplers = {st, sr};
  tinygltf::AnimationChannel ct, cr;
  ct.sampler = 0;
  ct.target_node = 0;
  ct.target_path = "translation";
  cr.sampler = 1;
  cr.target_node = 1;
  cr.target_path = "rotation";
  anim.channels = {ct, cr};
  m.animations = {anim};
  tinygltf::Scene scene;
  scene.nodes = {0, 2};
  m.scenes = {scene};
  m.defaultScene = 0;
  m.buffers[0].data.resize((m.buffers[0].data.size() + 3) / 4 * 4);
  tinygltf::TinyGLTF writer;
  ASSERT_TRUE(writer.WriteGltfSceneToFile(&m, path.string(), true, true, false, true));
}

TEST(TgtGltf, EvaluatesSkinAtFrameTimesInZUp) {
  const fs::path dir = fs::temp_directory_path() / ("sbmpd_gltf_" + std::to_string(::getpid()));
  fs::create_directories(dir);
  WriteTwoBoneGlb(dir / "avatar.glb");
  GltfSkinInfo info;
  const VertexSequence v = ReadVerticesGltf(dir / "avatar.glb", 4.0, -1, -1, &info);
  EXPECT_EQ(info.joints, 2);
  EXPECT_EQ(info.vertices, 3);
  EXPECT_DOUBLE_EQ(info.animation_seconds, 1.0);
  ASSERT_EQ(v.frames, 5);  // t = 0, 0.25, ..., 1
  ASSERT_EQ(v.vertices, 3);
  for (int64_t f = 0; f < v.frames; ++f) {
    const double t = f / 4.0, a = t * M_PI / 2;  // slerp of a single-axis rotation is linear in angle
    // glTF-space expectations, then (x, y, z) -> (x, -z, y).
    const Eigen::Vector3d v0(0.5 + t, 0, 0);
    const Eigen::Vector3d v1(t - std::sin(a), 1 + std::cos(a), 0);
    // vertex 2 (0.25, 1.5): root part (0.25 + t, 1.5); child part: child-local (0.25, 0.5) rotated.
    const Eigen::Vector3d c2(t + 0.25 * std::cos(a) - 0.5 * std::sin(a), 1 + 0.25 * std::sin(a) + 0.5 * std::cos(a), 0);
    const Eigen::Vector3d v2 = 0.5 * Eigen::Vector3d(0.25 + t, 1.5, 0) + 0.5 * c2;
    const Eigen::Vector3d expected[3] = {v0, v1, v2};
    for (int i = 0; i < 3; ++i) {
      const float* p = v.frame(f) + 3 * i;
      EXPECT_NEAR(p[0], expected[i].x(), 1e-5) << "frame " << f << " vertex " << i;
      EXPECT_NEAR(p[1], -expected[i].z(), 1e-5) << "frame " << f << " vertex " << i;
      EXPECT_NEAR(p[2], expected[i].y(), 1e-5) << "frame " << f << " vertex " << i;
    }
  }
  // A fixed frame count past the end clamps to the last key.
  const VertexSequence longer = ReadVerticesGltf(dir / "avatar.glb", 4.0, 8);
  EXPECT_EQ(longer.frames, 8);
  EXPECT_NEAR(longer.frame(7)[3], v.frame(4)[3], 1e-6);
  fs::remove_all(dir);
}

TEST(TgtGltf, ErrorsNameTheFile) {
  const fs::path dir = fs::temp_directory_path() / ("sbmpd_gltf_bad_" + std::to_string(::getpid()));
  fs::create_directories(dir);
  std::ofstream(dir / "broken.glb") << "not a glb";
  try {
    ReadVerticesGltf(dir / "broken.glb", 30);
    ADD_FAILURE() << "no throw";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("broken.glb"), std::string::npos);
    EXPECT_EQ(std::string(e.what()).find('\n'), std::string::npos);
  }
  EXPECT_THROW(ReadVerticesGltf(dir / "missing.glb", 30), Error);
  fs::remove_all(dir);
}

// Regression (issue 12): a NaN keyframe time made the sampler's binary search index past the
// keyframes (a heap overread under ASan). Now: a one-line error naming the file.
TEST(TgtGltf, NonIncreasingOrNanKeyframeTimesAreAnError) {
  const fs::path dir = fs::temp_directory_path() / ("sbmpd_gltf_nan_" + std::to_string(::getpid()));
  fs::create_directories(dir);
  for (const auto& times : {std::vector<float>{0, std::nanf("")}, std::vector<float>{std::nanf(""), 1},
                            std::vector<float>{1, 0.5f}}) {
    WriteTwoBoneGlb(dir / "avatar.glb", times);
    try {
      ReadVerticesGltf(dir / "avatar.glb", 30);
      ADD_FAILURE() << "no throw";
    } catch (const Error& e) {
      EXPECT_NE(std::string(e.what()).find("avatar.glb"), std::string::npos) << e.what();
      EXPECT_TRUE(std::string(e.what()).find("keyframe times") != std::string::npos ||
                  std::string(e.what()).find("non-finite") != std::string::npos) << e.what();
    }
  }
  fs::remove_all(dir);
}

// Regression (issue 12): a huge animation length at a high rate overflowed the frame count.
TEST(TgtGltf, FrameCountBeyondTheLimitIsAnError) {
  const fs::path dir = fs::temp_directory_path() / ("sbmpd_gltf_long_" + std::to_string(::getpid()));
  fs::create_directories(dir);
  WriteTwoBoneGlb(dir / "avatar.glb", {0, 3e38f});
  EXPECT_THROW(ReadVerticesGltf(dir / "avatar.glb", 1e6), Error);
  EXPECT_THROW(ReadVerticesGltf(dir / "avatar.glb", 30, int64_t{1} << 40), Error);
  fs::remove_all(dir);
}

// Regression (issue 12): out-of-range indices in the file were internal errors (std::out_of_range).
TEST(TgtGltf, GarbageBytesAreAnErrorNotACrash) {
  const fs::path dir = fs::temp_directory_path() / ("sbmpd_gltf_garbage_" + std::to_string(::getpid()));
  fs::create_directories(dir);
  WriteTwoBoneGlb(dir / "avatar.glb");
  std::ifstream in(dir / "avatar.glb", std::ios::binary);
  const std::string good((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  // Every single-byte change of the JSON chunk either loads or fails with sbmpd::Error.
  int errors = 0;
  for (size_t i = 20; i < std::min<size_t>(good.size(), 1200); i += 3) {
    std::string bad = good;
    bad[i] = static_cast<char>(bad[i] ^ 0x5A);
    try {
      ParseVerticesGltf(bad, "mutated.glb", false, dir, 30);
    } catch (const Error&) {
      ++errors;
    }
  }
  EXPECT_GT(errors, 0);
  fs::remove_all(dir);
}

}  // namespace
}  // namespace sbmpd
