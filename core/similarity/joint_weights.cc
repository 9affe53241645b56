#include "core/similarity/joint_weights.h"

#include <algorithm>
#include <cmath>
#include <utility>

#include "core/io/atomic_file.h"
#include "core/io/embedded_files.h"
#include "core/io/error.h"

namespace sbmpd {
namespace {

constexpr const char* kEmbeddedPath = "rigs/joint_weights.json";
constexpr const char* kEmbeddedOrigin = "<built-in rigs/joint_weights.json>";

std::string Joined(const std::vector<std::string>& names) {
  std::string out;
  for (const auto& n : names) out += (out.empty() ? "" : ", ") + n;
  return out;
}

std::vector<std::string> NamesOf(const std::vector<JointWeights>& sets) {
  std::vector<std::string> names;
  for (const auto& s : sets) names.push_back(s.name());
  return names;
}

const std::vector<JointWeights>& BuiltInSets() {
  static const std::vector<JointWeights> sets = [] {
    const auto bytes = EmbeddedFile(kEmbeddedPath);
    if (!bytes) throw Error(kEmbeddedOrigin, "not embedded in this build (core/CMakeLists.txt)");
    return ParseJointWeights(*bytes, kEmbeddedOrigin);
  }();
  return sets;
}

// The set `name` of `sets`, or the only one when `name` is empty.
JointWeights Pick(const std::vector<JointWeights>& sets, const std::string& name, const std::string& origin) {
  if (name.empty()) {
    if (sets.size() == 1) return sets.front();
    throw Error(origin, "holds several joint-weight sets (" + Joined(NamesOf(sets)) + "): choose one as FILE#SET");
  }
  for (const auto& s : sets)
    if (s.name() == name) return s;
  throw Error(origin, "no joint-weight set '" + name + "' (known: " + Joined(NamesOf(sets)) + ")");
}

}  // namespace

JointWeights::JointWeights() : name_("uniform"), source_("equal weights (the poster's uniform sum)"), origin_("built-in") {
  normalised_.fill(1.0 / kNumJoints);
  relative_.fill(1.0);
}

JointWeights::JointWeights(std::string name, std::string source, std::string origin,
                           const std::array<double, kNumJoints>& weights)
    : name_(std::move(name)), source_(std::move(source)), origin_(std::move(origin)) {
  const auto& joints = Body25JointNames();
  double sum = 0, max = 0;
  for (int j = 0; j < kNumJoints; ++j) {
    if (!std::isfinite(weights[j]) || weights[j] < 0)
      throw Error(origin_, "set '" + name_ + "': weight of " + joints[j] + " must be a finite number >= 0");
    sum += weights[j];
    max = std::max(max, weights[j]);
  }
  if (!(sum > 0) || !std::isfinite(sum)) throw Error(origin_, "set '" + name_ + "': the weights must have a positive sum");
  uniform_ = true;
  for (int j = 0; j < kNumJoints; ++j) {
    normalised_[j] = weights[j] / sum;
    relative_[j] = weights[j] / max;
    uniform_ = uniform_ && weights[j] == max;
  }
}

const JointWeights& UniformJointWeights() {
  static const JointWeights uniform;
  return uniform;
}

const JointWeights& DefaultJointWeights() {
  static const JointWeights weights = BuiltInJointWeights("body-surface");
  return weights;
}

std::vector<JointWeights> ParseJointWeights(std::string_view json, const std::string& origin) {
  nlohmann::ordered_json doc;  // keeps the file's order of the sets
  try {
    doc = nlohmann::ordered_json::parse(json.begin(), json.end());
  } catch (const nlohmann::json::exception& e) {
    throw Error(origin, std::string("not valid JSON: ") + e.what());
  }
  if (!doc.is_object() || !doc.contains("sets") || !doc["sets"].is_object() || doc["sets"].empty())
    throw Error(origin, "no \"sets\" object (not a joint-weights file? see docs/joint-weights.md)");
  const auto& joints = Body25JointNames();
  std::vector<JointWeights> out;
  for (const auto& [name, set] : doc["sets"].items()) {
    const std::string where = "set '" + name + "': ";
    if (!set.is_object() || !set.contains("weights") || !set["weights"].is_array())
      throw Error(origin, where + "needs a \"weights\" list of [joint, weight] pairs");
    const auto& list = set["weights"];
    if (list.size() != kNumJoints)
      throw Error(origin, where + "needs 25 weights (one per BODY_25 joint), has " + std::to_string(list.size()));
    std::array<double, kNumJoints> w{};
    for (int j = 0; j < kNumJoints; ++j) {
      const auto& pair = list[static_cast<size_t>(j)];
      if (!pair.is_array() || pair.size() != 2 || !pair[0].is_string() || !pair[1].is_number())
        throw Error(origin, where + "weight " + std::to_string(j + 1) + " must be a [\"joint\", number] pair");
      if (pair[0].get<std::string>() != joints[j])
        throw Error(origin, where + "weight " + std::to_string(j + 1) + " is for '" + pair[0].get<std::string>() +
                                "', expected '" + joints[j] + "' (BODY_25 order)");
      w[j] = pair[1].get<double>();
    }
    const std::string source = set.contains("source") && set["source"].is_string() ? set["source"].get<std::string>() : "";
    out.emplace_back(name, source, origin, w);
  }
  return out;
}

JointWeights BuiltInJointWeights(const std::string& name) {
  if (name.empty()) throw Error(kEmbeddedOrigin, "no joint-weight set named (known: " + Joined(BuiltInJointWeightNames()) + ")");
  return Pick(BuiltInSets(), name, kEmbeddedOrigin);
}

std::vector<std::string> BuiltInJointWeightNames() { return NamesOf(BuiltInSets()); }

JointWeights LoadJointWeightsFile(const std::filesystem::path& file, const std::string& name) {
  return Pick(ParseJointWeights(ReadFile(file), file.string()), name, file.string());
}

JointWeights ResolveJointWeights(const std::string& spec) {
  const auto builtin = BuiltInJointWeightNames();
  if (std::find(builtin.begin(), builtin.end(), spec) != builtin.end()) return BuiltInJointWeights(spec);
  std::error_code ec;
  if (std::filesystem::is_regular_file(spec, ec)) return LoadJointWeightsFile(spec);
  const size_t hash = spec.rfind('#');
  if (hash != std::string::npos && std::filesystem::is_regular_file(spec.substr(0, hash), ec))
    return LoadJointWeightsFile(spec.substr(0, hash), spec.substr(hash + 1));
  throw Error(spec, "joint weights: neither a built-in set (" + Joined(builtin) + ") nor a file (FILE or FILE#SET)");
}

nlohmann::json JointWeightsRecord(const JointWeights& weights) {
  nlohmann::json w = nlohmann::json::array();
  const auto& joints = Body25JointNames();
  for (int j = 0; j < kNumJoints; ++j) w.push_back({joints[j], weights.weight(j)});
  return {{"name", weights.name()}, {"source", weights.source()}, {"origin", weights.origin()}, {"weights", w}};
}

}  // namespace sbmpd
