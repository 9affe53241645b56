#include "core/keypoints/keypoint_model.h"

#include <algorithm>

#include <nlohmann/json.hpp>

#include "core/io/atomic_file.h"
#include "core/io/embedded_files.h"
#include "core/io/error.h"

namespace sbmpd {
namespace {


}  // namespace

std::string_view EmbeddedKeypointModelsJson() {
  const auto bytes = EmbeddedFile("core/keypoints/models/keypoint_models.json");
  if (!bytes) throw Error("<built-in keypoint models>", "not embedded in this build (core/CMakeLists.txt)");
  return *bytes;
}

std::map<std::string, KeypointModel> ParseKeypointModels(std::string_view json, const std::string& source) {
  nlohmann::json doc;
  try {
    doc = nlohmann::json::parse(json.begin(), json.end());
  } catch (const nlohmann::json::exception& e) {
    throw Error(source, std::string("invalid JSON: ") + e.what());
  }
  if (!doc.is_object() || !doc.contains("models") || !doc["models"].is_object()) {
    throw Error(source, "no \"models\" object (not a keypoint-models file?)");
  }
  const auto& body25 = Body25JointNames();
  std::map<std::string, KeypointModel> out;
  for (const auto& [name, m] : doc["models"].items()) {
    const std::string where = "model '" + name + "': ";
    KeypointModel model;
    model.name = name;
    if (!m.is_object() || !m.contains("keypoints") || !m["keypoints"].is_array() || m["keypoints"].empty()) {
      throw Error(source, where + "needs a non-empty \"keypoints\" list");
    }
    if (m.contains("description") && m["description"].is_string()) model.description = m["description"].get<std::string>();
    std::map<std::string, int> index;
    for (const auto& k : m["keypoints"]) {
      if (!k.is_string()) throw Error(source, where + "keypoint names must be strings");
      const std::string kn = k.get<std::string>();
      if (!index.emplace(kn, model.num_keypoints()).second) throw Error(source, where + "keypoint '" + kn + "' listed twice");
      model.keypoints.push_back(kn);
    }
    if (!m.contains("to_body25") || !m["to_body25"].is_object()) throw Error(source, where + "needs a \"to_body25\" object");
    for (const auto& [joint, srcs] : m["to_body25"].items()) {
      int j = -1;
      for (int b = 0; b < kNumJoints; ++b) if (body25[b] == joint) j = b;
      if (j < 0) throw Error(source, where + "'" + joint + "' is not a BODY_25 joint");
      if (!srcs.is_array() || srcs.empty()) throw Error(source, where + "'" + joint + "' needs a non-empty list of source keypoints");
      for (const auto& s : srcs) {
        const auto it = s.is_string() ? index.find(s.get<std::string>()) : index.end();
        if (it == index.end()) throw Error(source, where + "'" + joint + "': source " + s.dump() + " is not one of the model's keypoints");
        model.sources[j].push_back(it->second);
      }
    }
    for (int j = 0; j < kNumJoints; ++j) model.body25_mirror[static_cast<size_t>(j)] = j;
    if (m.contains("mirror")) {
      const auto& pairs = m["mirror"];
      if (!pairs.is_array()) throw Error(source, where + "\"mirror\" must be a list of [left, right] keypoint pairs");
      std::vector<int> swap(static_cast<size_t>(model.num_keypoints()));
      for (int k = 0; k < model.num_keypoints(); ++k) swap[static_cast<size_t>(k)] = k;
      std::vector<bool> seen(swap.size(), false);
      for (const auto& pr : pairs) {
        if (!pr.is_array() || pr.size() != 2) throw Error(source, where + "mirror: " + pr.dump() + " is not a [left, right] pair");
        int ab[2];
        for (int i = 0; i < 2; ++i) {
          const auto it = pr[static_cast<size_t>(i)].is_string() ? index.find(pr[static_cast<size_t>(i)].get<std::string>()) : index.end();
          if (it == index.end()) throw Error(source, where + "mirror: " + pr[static_cast<size_t>(i)].dump() + " is not one of the model's keypoints");
          if (seen[static_cast<size_t>(it->second)]) throw Error(source, where + "mirror: " + pr[static_cast<size_t>(i)].dump() + " is paired twice");
          seen[static_cast<size_t>(it->second)] = true;
          ab[i] = it->second;
        }
        if (ab[0] == ab[1]) throw Error(source, where + "mirror: " + pr.dump() + " pairs a keypoint with itself");
        swap[static_cast<size_t>(ab[0])] = ab[1];
        swap[static_cast<size_t>(ab[1])] = ab[0];
      }
      // BODY_25 joint j mirrors to the joint made of the mirrored sources of j (as a set).
      for (int j = 0; j < kNumJoints; ++j) {
        const auto& srcs = model.sources[static_cast<size_t>(j)];
        if (srcs.empty()) continue;
        std::vector<int> want;
        for (int s : srcs) want.push_back(swap[static_cast<size_t>(s)]);
        std::sort(want.begin(), want.end());
        int found = -1;
        for (int k = 0; k < kNumJoints && found < 0; ++k) {
          std::vector<int> have = model.sources[static_cast<size_t>(k)];
          std::sort(have.begin(), have.end());
          if (have == want) found = k;
        }
        if (found < 0) {
          throw Error(source, where + "mirror: the mirror image of BODY_25 '" + body25[static_cast<size_t>(j)] +
                                  "' is made of keypoints no BODY_25 joint is mapped from");
        }
        model.body25_mirror[static_cast<size_t>(j)] = found;
      }
      model.has_mirror = !pairs.empty();
    }
    model.identity = model.num_keypoints() == kNumJoints;
    for (int j = 0; j < kNumJoints && model.identity; ++j) {
      model.identity = model.keypoints[j] == body25[j] && model.sources[j] == std::vector<int>{j};
    }
    out.emplace(name, std::move(model));
  }
  if (out.empty()) throw Error(source, "no models");
  return out;
}

KeypointModel LoadKeypointModel(const std::string& name, const std::filesystem::path& models_file) {
  const std::filesystem::path& file = models_file;
  std::map<std::string, KeypointModel> models;
  std::string source;
  if (file.empty()) {
    source = "<built-in keypoint models>";
    models = ParseKeypointModels(EmbeddedKeypointModelsJson(), source);
  } else {
    source = file.string();
    models = ParseKeypointModels(ReadFile(file), source);
  }
  const auto it = models.find(name);
  if (it == models.end()) {
    std::string known;
    for (const auto& [n, m] : models) known += (known.empty() ? "" : ", ") + n;
    throw Error(source, "no keypoint model '" + name + "' (known: " + known + ")");
  }
  return it->second;
}

const std::array<int, kNumJoints>& BuiltinBody25Mirror() {
  static const std::array<int, kNumJoints> mirror =
      ParseKeypointModels(EmbeddedKeypointModelsJson(), "<built-in keypoint models>").at("body25").body25_mirror;
  return mirror;
}

PersonKeypoints MapToBody25(const KeypointModel& model, const PersonKeypoints& person) {
  if (model.identity) return person;
  PersonKeypoints out(kNumJoints);
  for (int j = 0; j < kNumJoints; ++j) {
    const auto& srcs = model.sources[j];
    if (srcs.empty()) continue;
    Eigen::Vector2d sum(0, 0);
    double conf = 1e300;
    for (int s : srcs) {
      const Keypoint2D& k = person.at(static_cast<size_t>(s));
      if (!(k.confidence > 0.0)) { conf = 0; break; }
      sum += k.pixel;
      conf = std::min(conf, k.confidence);
    }
    if (conf > 0.0) out[j] = {sum / static_cast<double>(srcs.size()), conf};
  }
  return out;
}

}  // namespace sbmpd
