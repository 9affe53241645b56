// Deformed avatar vertices per frame: the ground truth of method.md section 6. One avatar, one
// mesh topology, so vertex v of any frame of any clip is the same point of the body.
#pragma once

#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

namespace sbmpd {

// frames x vertices x 3 floats, world metres, Z up (points_in_world), C order.
struct VertexSequence {
  int64_t frames = 0, vertices = 0;
  std::vector<float> xyz;

  const float* frame(int64_t f) const { return xyz.data() + f * vertices * 3; }
  float* frame(int64_t f) { return xyz.data() + f * vertices * 3; }
};

// Reads vertices.npy (float32 or float64, shape frames x vertices x 3). Throws
// sbmpd::Error("<path>: <problem>") on another shape, no frames or vertices, or a non-finite value.
VertexSequence ReadVerticesNpy(const std::filesystem::path& path);

// Writes float32 frames x vertices x 3 (atomically).
void WriteVerticesNpy(const std::filesystem::path& path, const VertexSequence& v);

// Concatenates clips frame-wise. Throws sbmpd::Error naming the clip whose vertex count differs.
VertexSequence Concatenate(const std::vector<VertexSequence>& clips, const std::vector<std::string>& names);

}  // namespace sbmpd
