// 2D keypoint models (OpenPose BODY_25, BODY_25B, ...) and their map onto sbmpd's internal
// BODY_25 skeleton. The models are data (core/keypoints/models/keypoint_models.json, docs/formats.md):
// each lists its keypoint names in file order and, for each BODY_25 joint, the source keypoints
// whose mean stands for it (BODY_25B has no MidHip: the mean of its hips). A model such as COCO-17
// is added by editing that file, without code.
#pragma once

#include <array>
#include <filesystem>
#include <map>
#include <string>
#include <string_view>
#include <vector>

#include "core/keypoints/openpose_json.h"
#include "core/skeleton/body25.h"

namespace sbmpd {

struct KeypointModel {
  std::string name, description;
  std::vector<std::string> keypoints;  // the model's keypoint names, in file order
  // For each BODY_25 joint, the indices (into `keypoints`) averaged for it; empty = never present.
  std::array<std::vector<int>, kNumJoints> sources;
  // True when the file order is BODY_25's and every joint maps to itself: mapping is a no-op.
  bool identity = false;
  // For each BODY_25 joint, the joint it becomes in a mirrored view (its own index when it has no
  // left/right counterpart, e.g. Nose or MidHip), derived from the model's "mirror" pairs. All
  // joints map to themselves when the model lists no pairs (has_mirror false).
  std::array<int, kNumJoints> body25_mirror{};
  bool has_mirror = false;

  int num_keypoints() const { return static_cast<int>(keypoints.size()); }
};

// Parses a keypoint-models document. Throws sbmpd::Error("<source>: <problem>") for invalid JSON,
// a model without keypoints, a BODY_25 joint name that does not exist, a source keypoint that is
// not in the model's list, or "mirror" pairs that name unknown keypoints, repeat one, or map a
// BODY_25 joint onto keypoints no BODY_25 joint is made of.
std::map<std::string, KeypointModel> ParseKeypointModels(std::string_view json, const std::string& source);

// core/keypoints/models/keypoint_models.json as compiled into the library (core/io/embedded_files.h).
std::string_view EmbeddedKeypointModelsJson();

// The model `name` ("body25", "body25b", ...) from `models_file`, or when that is empty from the
// built-in models file. Throws sbmpd::Error naming the file and listing the known models when
// `name` is not one of them.
KeypointModel LoadKeypointModel(const std::string& name, const std::filesystem::path& models_file = {});

// The BODY_25 mirror map of the built-in body25 model (parsed once): the default of
// TriangulationOptions::mirror.
const std::array<int, kNumJoints>& BuiltinBody25Mirror();

// Maps one detected person of `model` to BODY_25 (25 keypoints). A joint made of several sources
// is their mean pixel, with the smallest of their confidences; it is absent (0,0,0) when any
// source is undetected. The mean of 2D pixels differs from the projection of the 3D mean only by
// perspective (sub-pixel for hips ~0.2 m apart seen from >= 2 m).
PersonKeypoints MapToBody25(const KeypointModel& model, const PersonKeypoints& person);

}  // namespace sbmpd
