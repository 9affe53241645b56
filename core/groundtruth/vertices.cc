#include "core/groundtruth/vertices.h"

#include <cmath>
#include <string>

#include "core/io/error.h"
#include "core/io/npy.h"

namespace sbmpd {

VertexSequence ReadVerticesNpy(const std::filesystem::path& path) {
  const NpyArray a = ReadNpy(path);
  if (a.shape.size() != 3 || a.shape[2] != 3) {
    std::string s;
    for (size_t i = 0; i < a.shape.size(); ++i) s += (i ? " x " : "") + std::to_string(a.shape[i]);
    throw Error(path.string(), "expected shape frames x vertices x 3, got " + (s.empty() ? "a scalar" : s));
  }
  if (a.shape[0] == 0 || a.shape[1] == 0) throw Error(path.string(), "no frames or no vertices");
  VertexSequence v;
  v.frames = a.shape[0];
  v.vertices = a.shape[1];
  v.xyz.resize(a.values.size());
  for (size_t i = 0; i < a.values.size(); ++i) {
    if (!std::isfinite(a.values[i])) {
      const int64_t per_frame = v.vertices * 3;
      throw Error(path.string(), "non-finite value at frame " + std::to_string(i / per_frame) + ", vertex " +
                                     std::to_string((i % per_frame) / 3));
    }
    v.xyz[i] = static_cast<float>(a.values[i]);
  }
  return v;
}

void WriteVerticesNpy(const std::filesystem::path& path, const VertexSequence& v) {
  WriteNpy(path, {v.frames, v.vertices, 3}, v.xyz.data());
}

VertexSequence Concatenate(const std::vector<VertexSequence>& clips, const std::vector<std::string>& names) {
  VertexSequence out;
  if (clips.empty()) return out;
  out.vertices = clips[0].vertices;
  for (size_t c = 0; c < clips.size(); ++c) {
    if (clips[c].vertices != out.vertices) {
      throw Error(c < names.size() ? names[c] : "clip " + std::to_string(c),
                  "has " + std::to_string(clips[c].vertices) + " vertices per frame, the first clip " +
                      std::to_string(out.vertices) + ": every clip must use the same avatar mesh");
    }
    out.frames += clips[c].frames;
    out.xyz.insert(out.xyz.end(), clips[c].xyz.begin(), clips[c].xyz.end());
  }
  return out;
}

}  // namespace sbmpd
