// Avatar vertices from an animated, skinned glTF 2.0 file (.glb or .gltf), by evaluating the
// skin the way a glTF viewer does (glTF 2.0 specification, "Skins" and "Animations"):
//   - each node's local transform: its TRS (or matrix), with the animation's channels sampled at
//     t = frame / fps (STEP, LINEAR with quaternion slerp, CUBICSPLINE; clamped at the ends);
//   - joint matrix_j = world_from_joint_node_j * inverse_bind_matrix_j;
//   - skinned vertex = sum_k weight_k * joint_matrix_{joint_k} * bind_position (JOINTS_0/WEIGHTS_0
//     and, when present, JOINTS_1/WEIGHTS_1); the skinned mesh node's own transform is ignored,
//     as the specification requires.
// glTF is Y up; the result is in the project's Z-up world: Blender (x, y, z) = glTF (x, -z, y).
// Every skinned mesh primitive is included, in node then primitive order. The vertex order is the
// glTF file's (it differs from vertices.npy, and the exporter may split vertices at seams), which
// the TGT does not depend on beyond that duplication: mean and alignment run over all vertices.
#pragma once

#include <filesystem>
#include <string>

#include "core/groundtruth/vertices.h"

namespace sbmpd {

struct GltfSkinInfo {
  int64_t skinned_primitives = 0, joints = 0, vertices = 0;
  double animation_seconds = 0;  // last keyframe time of the chosen animation (0: none)
  std::string animation_name;
};

// Samples frames 0 .. frames-1 at t = frame / fps (frames < 0: every frame up to the animation's
// end, floor(seconds * fps) + 1). Uses animation `animation_index` (-1: the one with the most
// channels; no animation: the rest pose for every frame). Throws sbmpd::Error("<path>: <problem>")
// when the file cannot be read, has no skinned mesh, or its accessors are malformed.
// Accessors are bounds- and overflow-checked, values must be finite, keyframe times strictly
// increasing; the output is bounded by kMaxFrames and kMaxVertexFloats (docs/limits.md).
VertexSequence ReadVerticesGltf(const std::filesystem::path& path, double fps, int64_t frames = -1,
                                int animation_index = -1, GltfSkinInfo* info = nullptr);
// The same from the file's bytes (`ascii`: .gltf JSON, else .glb); `file` names it in errors,
// external buffers of a .gltf are looked up in `base_dir`.
VertexSequence ParseVerticesGltf(const std::string& bytes, const std::string& file, bool ascii,
                                 const std::filesystem::path& base_dir, double fps, int64_t frames = -1,
                                 int animation_index = -1, GltfSkinInfo* info = nullptr);

}  // namespace sbmpd
