#include "core/groundtruth/gltf_skin.h"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstring>
#include <string>
#include <vector>

#include <Eigen/Geometry>

#define TINYGLTF_NO_STB_IMAGE
#define TINYGLTF_NO_STB_IMAGE_WRITE
#define TINYGLTF_IMPLEMENTATION
#include <tiny_gltf.h>

#include "core/io/checked_math.h"
#include "core/io/error.h"
#include "core/io/input_file.h"
#include "core/io/limits.h"
#include "core/io/parallel.h"

namespace sbmpd {
namespace {

int ComponentsOf(int type) {
  switch (type) {
    case TINYGLTF_TYPE_SCALAR: return 1;
    case TINYGLTF_TYPE_VEC2: return 2;
    case TINYGLTF_TYPE_VEC3: return 3;
    case TINYGLTF_TYPE_VEC4: return 4;
    case TINYGLTF_TYPE_MAT4: return 16;
    default: return 0;
  }
}

// All elements of an accessor widened to float (normalised integers mapped to [0, 1] when
// `normalized`; plain integers, e.g. joint indices, kept as their values). Sparse accessors and
// accessors without a buffer view are rejected.
std::vector<float> ReadAccessor(const tinygltf::Model& m, int index, const std::string& file, int expect_components,
                                const char* what) {
  if (index < 0 || index >= static_cast<int>(m.accessors.size())) throw Error(file, std::string(what) + ": no accessor");
  const tinygltf::Accessor& a = m.accessors[index];
  const int comps = ComponentsOf(a.type);
  if (comps != expect_components) {
    throw Error(file, std::string(what) + ": accessor " + std::to_string(index) + " has " + std::to_string(comps) +
                          " components, expected " + std::to_string(expect_components));
  }
  if (a.sparse.isSparse) throw Error(file, std::string(what) + ": sparse accessors are not supported");
  if (a.bufferView < 0 || a.bufferView >= static_cast<int>(m.bufferViews.size())) {
    throw Error(file, std::string(what) + ": accessor without a buffer view");
  }
  const tinygltf::BufferView& view = m.bufferViews[a.bufferView];
  if (view.buffer < 0 || view.buffer >= static_cast<int>(m.buffers.size()))
    throw Error(file, std::string(what) + ": buffer view " + std::to_string(a.bufferView) + " names no buffer");
  const tinygltf::Buffer& buffer = m.buffers[view.buffer];
  const int csize = tinygltf::GetComponentSizeInBytes(a.componentType);
  if (csize <= 0) throw Error(file, std::string(what) + ": unknown component type");
  const uint64_t elem = static_cast<uint64_t>(csize) * static_cast<uint64_t>(comps);
  const uint64_t stride = view.byteStride > 0 ? view.byteStride : elem;
  // start + (count - 1) * stride + elem <= buffer size, every step overflow-checked.
  uint64_t start = 0, last = 0, end = 0;
  const bool overflow = __builtin_add_overflow(static_cast<uint64_t>(view.byteOffset), static_cast<uint64_t>(a.byteOffset), &start) ||
                        (a.count > 0 && (__builtin_mul_overflow(static_cast<uint64_t>(a.count - 1), stride, &last) ||
                                         __builtin_add_overflow(start, last, &end) || __builtin_add_overflow(end, elem, &end)));
  if (overflow || (a.count > 0 && end > buffer.data.size()))
    throw Error(file, std::string(what) + ": accessor " + std::to_string(index) + " runs past its buffer");
  std::vector<float> out(a.count * comps);
  for (size_t e = 0; e < a.count; ++e) {
    const unsigned char* p = buffer.data.data() + start + e * stride;
    for (int c = 0; c < comps; ++c) {
      const unsigned char* q = p + c * csize;
      float v = 0;
      switch (a.componentType) {
        case TINYGLTF_COMPONENT_TYPE_FLOAT: std::memcpy(&v, q, 4); break;
        case TINYGLTF_COMPONENT_TYPE_UNSIGNED_BYTE: v = a.normalized ? *q / 255.f : *q; break;
        case TINYGLTF_COMPONENT_TYPE_BYTE: {
          const auto s = static_cast<int8_t>(*q);
          v = a.normalized ? std::max(s / 127.f, -1.f) : s;
          break;
        }
        case TINYGLTF_COMPONENT_TYPE_UNSIGNED_SHORT: {
          uint16_t s;
          std::memcpy(&s, q, 2);
          v = a.normalized ? s / 65535.f : s;
          break;
        }
        case TINYGLTF_COMPONENT_TYPE_SHORT: {
          int16_t s;
          std::memcpy(&s, q, 2);
          v = a.normalized ? std::max(s / 32767.f, -1.f) : s;
          break;
        }
        case TINYGLTF_COMPONENT_TYPE_UNSIGNED_INT: {
          uint32_t s;
          std::memcpy(&s, q, 4);
          v = static_cast<float>(s);
          break;
        }
        default: throw Error(file, std::string(what) + ": unsupported component type");
      }
      if (!std::isfinite(v))
        throw Error(file, std::string(what) + ": accessor " + std::to_string(index) + " holds a non-finite value");
      out[e * comps + c] = v;
    }
  }
  return out;
}

struct Trs {
  Eigen::Vector3d t{0, 0, 0}, s{1, 1, 1};
  Eigen::Quaterniond r{1, 0, 0, 0};
  bool has_matrix = false;
  Eigen::Matrix4d matrix = Eigen::Matrix4d::Identity();
  Eigen::Matrix4d Local() const {
    if (has_matrix) return matrix;
    Eigen::Matrix4d m = Eigen::Matrix4d::Identity();
    m.topLeftCorner<3, 3>() = r.normalized().toRotationMatrix() * s.asDiagonal();
    m.topRightCorner<3, 1>() = t;
    return m;
  }
};

Trs NodeRest(const tinygltf::Node& n) {
  Trs trs;
  if (n.matrix.size() == 16) {
    trs.has_matrix = true;
    for (int c = 0; c < 4; ++c)
      for (int r = 0; r < 4; ++r) trs.matrix(r, c) = n.matrix[c * 4 + r];  // column-major
  }
  if (n.translation.size() == 3) trs.t = {n.translation[0], n.translation[1], n.translation[2]};
  if (n.rotation.size() == 4) trs.r = Eigen::Quaterniond(n.rotation[3], n.rotation[0], n.rotation[1], n.rotation[2]);
  if (n.scale.size() == 3) trs.s = {n.scale[0], n.scale[1], n.scale[2]};
  return trs;
}

struct Channel {
  int node = -1;
  enum Path { kTranslation, kRotation, kScale } path;
  enum Interp { kStep, kLinear, kCubic } interp;
  std::vector<float> times, values;  // values: comps per key (x3 for CUBICSPLINE: in, value, out)
  int comps = 3;
};

// Sampled value of a channel at time t (clamped to the keyframe range).
Eigen::Vector4d Sample(const Channel& c, double t) {
  const int n = static_cast<int>(c.times.size());
  const int stride = c.interp == Channel::kCubic ? 3 * c.comps : c.comps;
  const int offset = c.interp == Channel::kCubic ? c.comps : 0;  // the value inside (in, value, out)
  auto value = [&](int k, int part_offset) {
    Eigen::Vector4d v(0, 0, 0, 0);
    for (int i = 0; i < c.comps; ++i) v[i] = c.values[k * stride + part_offset + i];
    return v;
  };
  if (n == 1 || t <= c.times[0]) return value(0, offset);
  if (t >= c.times[n - 1]) return value(n - 1, offset);
  const int k = static_cast<int>(std::upper_bound(c.times.begin(), c.times.end(), t) - c.times.begin()) - 1;
  const double t0 = c.times[k], t1 = c.times[k + 1], dt = t1 - t0;
  const double u = dt > 0 ? (t - t0) / dt : 0.0;
  Eigen::Vector4d out;
  if (c.interp == Channel::kStep) {
    out = value(k, offset);
  } else if (c.interp == Channel::kCubic) {
    const Eigen::Vector4d p0 = value(k, offset), m0 = value(k, 2 * c.comps) * dt;
    const Eigen::Vector4d p1 = value(k + 1, offset), m1 = value(k + 1, 0) * dt;
    const double u2 = u * u, u3 = u2 * u;
    out = (2 * u3 - 3 * u2 + 1) * p0 + (u3 - 2 * u2 + u) * m0 + (-2 * u3 + 3 * u2) * p1 + (u3 - u2) * m1;
  } else if (c.path == Channel::kRotation) {
    const Eigen::Vector4d a = value(k, 0), b = value(k + 1, 0);
    const Eigen::Quaterniond qa(a[3], a[0], a[1], a[2]), qb(b[3], b[0], b[1], b[2]);
    const Eigen::Quaterniond q = qa.slerp(u, qb);
    return {q.x(), q.y(), q.z(), q.w()};
  } else {
    out = (1 - u) * value(k, 0) + u * value(k + 1, 0);
  }
  if (c.path == Channel::kRotation) out.normalize();
  return out;
}

struct SkinnedPrimitive {
  int skin = -1;
  std::vector<float> positions;                // bind pose, glTF coordinates
  std::vector<float> joints[2], weights[2];    // 4 per vertex per set
  int sets = 0;
};

}  // namespace

VertexSequence ReadVerticesGltf(const std::filesystem::path& path, double fps, int64_t frames, int animation_index,
                                GltfSkinInfo* info) {
  const std::string file = path.string();
  std::string ext = path.extension().string();
  std::transform(ext.begin(), ext.end(), ext.begin(), [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  const std::string bytes = ReadFile(path, kMaxBinaryFileBytes);
  return ParseVerticesGltf(bytes, file, ext == ".gltf", path.parent_path(), fps, frames, animation_index, info);
}

VertexSequence ParseVerticesGltf(const std::string& bytes, const std::string& file, bool ascii,
                                 const std::filesystem::path& base_dir, double fps, int64_t frames,
                                 int animation_index, GltfSkinInfo* info) {
  if (!(fps > 0) || !std::isfinite(fps)) throw Error(file, "fps must be positive");
  tinygltf::Model model;
  tinygltf::TinyGLTF loader;
  std::string err, warn;
  bool ok = false;
  try {
    ok = ascii ? loader.LoadASCIIFromString(&model, &err, &warn, bytes.data(), static_cast<unsigned>(bytes.size()),
                                            base_dir.string())
               : loader.LoadBinaryFromMemory(&model, &err, &warn, reinterpret_cast<const unsigned char*>(bytes.data()),
                                             static_cast<unsigned>(bytes.size()), base_dir.string());
  } catch (const std::exception& e) {
    err = e.what();
  }
  if (!ok) throw Error(file, "cannot read glTF: " + Printable(err.empty() ? std::string("unknown error") : err, 300));

  // Skinned primitives in node, then primitive order.
  std::vector<SkinnedPrimitive> prims;
  for (const tinygltf::Node& node : model.nodes) {
    if (node.mesh < 0 || node.skin < 0) continue;
    if (node.skin >= static_cast<int>(model.skins.size()) || node.mesh >= static_cast<int>(model.meshes.size())) {
      throw Error(file, "node '" + node.name + "' refers to a missing mesh or skin");
    }
    for (const tinygltf::Primitive& p : model.meshes[node.mesh].primitives) {
      auto attr = [&](const char* name) {
        auto it = p.attributes.find(name);
        return it == p.attributes.end() ? -1 : it->second;
      };
      if (attr("POSITION") < 0 || attr("JOINTS_0") < 0 || attr("WEIGHTS_0") < 0) {
        throw Error(file, "mesh '" + model.meshes[node.mesh].name + "': a skinned primitive needs POSITION, JOINTS_0, WEIGHTS_0");
      }
      SkinnedPrimitive sp;
      sp.skin = node.skin;
      sp.positions = ReadAccessor(model, attr("POSITION"), file, 3, "POSITION");
      sp.sets = attr("JOINTS_1") >= 0 && attr("WEIGHTS_1") >= 0 ? 2 : 1;
      for (int s = 0; s < sp.sets; ++s) {
        const std::string js = "JOINTS_" + std::to_string(s), ws = "WEIGHTS_" + std::to_string(s);
        sp.joints[s] = ReadAccessor(model, attr(js.c_str()), file, 4, js.c_str());
        sp.weights[s] = ReadAccessor(model, attr(ws.c_str()), file, 4, ws.c_str());
        if (sp.joints[s].size() != sp.positions.size() / 3 * 4 || sp.weights[s].size() != sp.joints[s].size()) {
          throw Error(file, js + "/" + ws + ": count differs from POSITION");
        }
      }
      prims.push_back(std::move(sp));
    }
  }
  if (prims.empty()) throw Error(file, "no skinned mesh (a node with both a mesh and a skin)");

  // Inverse bind matrices and joint nodes per skin.
  const size_t nodes = model.nodes.size();
  std::vector<std::vector<Eigen::Matrix4d>> ibm(model.skins.size());
  for (size_t s = 0; s < model.skins.size(); ++s) {
    const tinygltf::Skin& skin = model.skins[s];
    for (int j : skin.joints) {
      if (j < 0 || j >= static_cast<int>(nodes)) throw Error(file, "skin '" + skin.name + "': joint node out of range");
    }
    ibm[s].assign(skin.joints.size(), Eigen::Matrix4d::Identity());
    if (skin.inverseBindMatrices >= 0) {
      const std::vector<float> m = ReadAccessor(model, skin.inverseBindMatrices, file, 16, "inverseBindMatrices");
      if (m.size() != skin.joints.size() * 16) throw Error(file, "skin '" + skin.name + "': inverseBindMatrices count differs from joints");
      for (size_t j = 0; j < skin.joints.size(); ++j)
        for (int c = 0; c < 4; ++c)
          for (int r = 0; r < 4; ++r) ibm[s][j](r, c) = m[j * 16 + c * 4 + r];
    }
  }
  for (const SkinnedPrimitive& p : prims) {
    for (int set = 0; set < p.sets; ++set)
      for (float j : p.joints[set])
        if (!(j >= 0 && j < static_cast<float>(model.skins[p.skin].joints.size())))
          throw Error(file, "JOINTS index out of range of its skin");
  }

  // Hierarchy.
  std::vector<int> parent(nodes, -1);
  for (size_t i = 0; i < nodes; ++i)
    for (int c : model.nodes[i].children) {
      if (c < 0 || c >= static_cast<int>(nodes) || parent[c] >= 0) throw Error(file, "malformed node hierarchy");
      parent[c] = static_cast<int>(i);
    }
  std::vector<int> order;  // parents before children
  {
    std::vector<std::vector<int>> kids(nodes);
    std::vector<int> stack;
    for (size_t i = 0; i < nodes; ++i) (parent[i] < 0 ? stack : kids[parent[i]]).push_back(static_cast<int>(i));
    while (!stack.empty()) {
      const int n = stack.back();
      stack.pop_back();
      order.push_back(n);
      for (int k : kids[n]) stack.push_back(k);
    }
    if (order.size() != nodes) throw Error(file, "node hierarchy has a cycle");
  }

  // Animation channels.
  std::vector<Channel> channels;
  GltfSkinInfo local_info;
  if (!model.animations.empty()) {
    int chosen = animation_index;
    if (chosen < 0) {
      chosen = 0;
      for (size_t a = 1; a < model.animations.size(); ++a)
        if (model.animations[a].channels.size() > model.animations[chosen].channels.size()) chosen = static_cast<int>(a);
    }
    if (chosen >= static_cast<int>(model.animations.size())) throw Error(file, "no animation " + std::to_string(chosen));
    const tinygltf::Animation& anim = model.animations[chosen];
    local_info.animation_name = anim.name;
    for (const tinygltf::AnimationChannel& ch : anim.channels) {
      if (ch.target_path == "weights") continue;  // morph weights: not part of the skin
      if (ch.target_node < 0 || ch.target_node >= static_cast<int>(nodes)) continue;
      if (ch.sampler < 0 || ch.sampler >= static_cast<int>(anim.samplers.size())) throw Error(file, "animation channel without sampler");
      const tinygltf::AnimationSampler& smp = anim.samplers[ch.sampler];
      Channel c;
      c.node = ch.target_node;
      c.path = ch.target_path == "rotation" ? Channel::kRotation : ch.target_path == "scale" ? Channel::kScale : Channel::kTranslation;
      if (ch.target_path != "rotation" && ch.target_path != "scale" && ch.target_path != "translation") continue;
      c.interp = smp.interpolation == "STEP" ? Channel::kStep : smp.interpolation == "CUBICSPLINE" ? Channel::kCubic : Channel::kLinear;
      c.comps = c.path == Channel::kRotation ? 4 : 3;
      c.times = ReadAccessor(model, smp.input, file, 1, "animation input");
      c.values = ReadAccessor(model, smp.output, file, c.comps, "animation output");
      const size_t per_key = c.interp == Channel::kCubic ? 3 * c.comps : c.comps;
      if (c.times.empty() || c.values.size() != c.times.size() * per_key) throw Error(file, "animation sampler: output count differs from input");
      // The specification requires strictly increasing times; Sample's binary search needs them
      // (a NaN time made it index past the keyframes).
      for (size_t k = 1; k < c.times.size(); ++k)
        if (!(c.times[k] > c.times[k - 1]))
          throw Error(file, "animation sampler: keyframe times are not strictly increasing (key " + std::to_string(k) + ")");
      if (c.times.front() < 0) throw Error(file, "animation sampler: negative keyframe time");
      local_info.animation_seconds = std::max<double>(local_info.animation_seconds, c.times.back());
      channels.push_back(std::move(c));
    }
  }
  if (frames < 0) {
    const auto last = SaturatingFloor(local_info.animation_seconds * fps + 1e-6, 0, kMaxFrames);
    if (!last || *last >= kMaxFrames)
      throw Error(file, "the animation's " + std::to_string(local_info.animation_seconds) + " s at " + std::to_string(fps) +
                            " fps is more than the " + std::to_string(kMaxFrames) + "-frame limit (docs/limits.md)");
    frames = *last + 1;
  }
  if (frames > kMaxFrames) throw Error(file, std::to_string(frames) + " frames is more than the limit (docs/limits.md)");

  int64_t total_vertices = 0;
  for (const auto& p : prims) total_vertices += static_cast<int64_t>(p.positions.size() / 3);
  const auto floats = CheckedMul(frames, total_vertices);
  if (!floats || *floats > kMaxVertexFloats / 3)
    throw Error(file, std::to_string(frames) + " frames x " + std::to_string(total_vertices) +
                          " vertices is more than the " + std::to_string(kMaxVertexFloats) +
                          "-float limit on skinned output (docs/limits.md)");
  VertexSequence out;
  out.frames = frames;
  out.vertices = total_vertices;
  out.xyz.resize(static_cast<size_t>(frames * total_vertices * 3));
  std::vector<Trs> rest(nodes);
  for (size_t i = 0; i < nodes; ++i) rest[i] = NodeRest(model.nodes[i]);

  ParallelFor(0, frames, [&](int64_t f) {
    const double t = static_cast<double>(f) / fps;
    std::vector<Trs> pose = rest;
    for (const Channel& c : channels) {
      const Eigen::Vector4d v = Sample(c, t);
      Trs& n = pose[c.node];
      n.has_matrix = false;  // animated nodes use TRS (the specification forbids matrix + animation)
      if (c.path == Channel::kTranslation) n.t = v.head<3>();
      else if (c.path == Channel::kScale) n.s = v.head<3>();
      else n.r = Eigen::Quaterniond(v[3], v[0], v[1], v[2]);
    }
    std::vector<Eigen::Matrix4d> world(nodes);
    for (int n : order) world[n] = parent[n] < 0 ? pose[n].Local() : Eigen::Matrix4d(world[parent[n]] * pose[n].Local());
    std::vector<std::vector<Eigen::Matrix4d>> joint_mats(model.skins.size());
    for (size_t s = 0; s < model.skins.size(); ++s) {
      for (size_t j = 0; j < model.skins[s].joints.size(); ++j) joint_mats[s].push_back(world[model.skins[s].joints[j]] * ibm[s][j]);
    }
    float* dst = out.frame(f);
    for (const SkinnedPrimitive& p : prims) {
      const size_t nv = p.positions.size() / 3;
      for (size_t v = 0; v < nv; ++v) {
        Eigen::Matrix4d m = Eigen::Matrix4d::Zero();
        for (int set = 0; set < p.sets; ++set)
          for (int k = 0; k < 4; ++k) {
            const float w = p.weights[set][v * 4 + k];
            if (w != 0.f) m += w * joint_mats[p.skin][static_cast<size_t>(p.joints[set][v * 4 + k])];
          }
        const Eigen::Vector4d g = m * Eigen::Vector4d(p.positions[3 * v], p.positions[3 * v + 1], p.positions[3 * v + 2], 1.0);
        // glTF Y up -> Z up: (x, y, z)_zup = (x, -z, y)_gltf
        dst[0] = static_cast<float>(g.x());
        dst[1] = static_cast<float>(-g.z());
        dst[2] = static_cast<float>(g.y());
        dst += 3;
      }
    }
  }, 1);

  local_info.skinned_primitives = static_cast<int64_t>(prims.size());
  local_info.vertices = total_vertices;
  for (const auto& s : model.skins) local_info.joints += static_cast<int64_t>(s.joints.size());
  if (info) *info = local_info;
  return out;
}

}  // namespace sbmpd
