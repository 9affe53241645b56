// Per-joint weights w_j of the skeleton frame distance and its alignment (docs/joint-weights.md,
// after Kovar & Gleicher's weighted point-cloud alignment and distance). The named sets are data:
// rigs/joint_weights.json, compiled into the library (core/io/embedded_files.h); a user file in the
// same format may hold others.
#pragma once

#include <array>
#include <filesystem>
#include <string>
#include <string_view>
#include <vector>

#include <nlohmann/json.hpp>

#include "core/skeleton/body25.h"

namespace sbmpd {

class JointWeights {
 public:
  // Uniform weights (1/25 each): the poster's unweighted sum.
  JointWeights();
  // Normalises `weights` (BODY_25 order) to sum 1. Throws sbmpd::Error("<origin>: set '<name>': ...")
  // unless all 25 are finite and non-negative with a positive sum.
  JointWeights(std::string name, std::string source, std::string origin,
               const std::array<double, kNumJoints>& weights);

  const std::string& name() const { return name_; }
  const std::string& source() const { return source_; }  // the citation or rule it comes from
  const std::string& origin() const { return origin_; }  // built-in file or the user's path
  // Normalised weight of joint j (the 25 sum to 1).
  double weight(int j) const { return normalised_[j]; }
  // w_j / max_k w_k: what the distance kernels multiply by (exactly 1 for every joint when
  // uniform, so uniform weights reproduce the unweighted arithmetic bit for bit).
  double relative(int j) const { return relative_[j]; }
  bool uniform() const { return uniform_; }

 private:
  std::string name_, source_, origin_;
  std::array<double, kNumJoints> normalised_{}, relative_{};
  bool uniform_ = true;
};

// The uniform set, one shared instance (the default argument of the distance functions).
const JointWeights& UniformJointWeights();

// The study config's default set (similarity.joint_weights = "body-surface"), one shared
// instance: the default of DistanceOptions::weights.
const JointWeights& DefaultJointWeights();

// The built-in set `name` ("uniform", "body-surface", "segment-mass") from rigs/joint_weights.json
// as compiled into the library. Throws sbmpd::Error listing the known sets for another name.
JointWeights BuiltInJointWeights(const std::string& name);

// Names of the built-in sets, in file order.
std::vector<std::string> BuiltInJointWeightNames();

// A set from a user file in the rigs/joint_weights.json format: the set `name`, or when `name` is
// empty the file's only set. Throws sbmpd::Error naming the file for unreadable JSON, a missing
// or ambiguous set, or weights that are not 25 finite non-negative numbers with a positive sum
// listed under BODY_25's joint names in BODY_25 order.
JointWeights LoadJointWeightsFile(const std::filesystem::path& file, const std::string& name = {});

// Parses a joint-weights document (the embedded file or a user's); `origin` names it in errors.
std::vector<JointWeights> ParseJointWeights(std::string_view json, const std::string& origin);

// `spec` = the name of a built-in set, or PATH (a file with one set), or PATH#SET. Throws
// sbmpd::Error when it is none of these.
JointWeights ResolveJointWeights(const std::string& spec);

// {"name", "source", "origin", "weights": [[joint, w], ...] in BODY_25 order} for the metadata of
// an output (the weights normalised, in the file format).
nlohmann::json JointWeightsRecord(const JointWeights& weights);

}  // namespace sbmpd
