// A tiny skinned, animated glTF for tests and fuzz seeds (core/groundtruth/gltf_skin_test.cc,
// tests/fuzz/make_seeds.cc), written with TinyGLTF's writer.
#pragma once

#include <algorithm>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <vector>

#define TINYGLTF_NO_STB_IMAGE
#define TINYGLTF_NO_STB_IMAGE_WRITE
#include <tiny_gltf.h>

namespace sbmpd {

// Appends floats to buffer 0 and adds a view + accessor for them; returns the accessor index.
inline int AddFloats(tinygltf::Model* m, const std::vector<float>& v, int type, int count) {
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
// (0,0,0) -> (1,0,0), child rotates 0 -> 90 degrees about glTF +Z, both LINEAR, at `key_times`.
// Returns false when the file cannot be written.
inline bool WriteTwoBoneGlb(const std::filesystem::path& path, const std::vector<float>& key_times = {0, 1}) {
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
  return writer.WriteGltfSceneToFile(&m, path.string(), true, true, false, true);
}

}  // namespace sbmpd
