#include "core/similarity/joint_weights.h"

#include <gtest/gtest.h>

#include <filesystem>
#include <map>

#include "core/io/atomic_file.h"
#include "core/io/embedded_files.h"
#include "core/io/error.h"
#include "core/io/test_dirs.h"

namespace sbmpd {
namespace {

int JointIndex(const std::string& name) {
  const auto& names = Body25JointNames();
  for (int j = 0; j < kNumJoints; ++j)
    if (names[j] == name) return j;
  return -1;
}

double SumOf(const JointWeights& w, const std::vector<std::string>& joints) {
  double s = 0;
  for (const auto& j : joints) s += w.weight(JointIndex(j));
  return s;
}

// A joint-weights document with one set per entry of `sets` (weights in BODY_25 order).
std::string Document(const std::map<std::string, std::vector<double>>& sets) {
  nlohmann::json doc = {{"format", "sbmpd-joint-weights-1"}, {"sets", nlohmann::json::object()}};
  for (const auto& [name, w] : sets) {
    nlohmann::json list = nlohmann::json::array();
    for (size_t j = 0; j < w.size(); ++j) list.push_back({Body25JointNames()[j % kNumJoints], w[j]});
    doc["sets"][name] = {{"source", "test " + name}, {"weights", list}};
  }
  return doc.dump();
}

std::filesystem::path WriteDocument(const std::string& file, const std::string& text) {
  const auto path = TestDir("joint_weights") / file;
  WriteFileAtomic(path, text);
  return path;
}

// Expects `f` to throw sbmpd::Error whose message starts with `prefix` and contains `part`.
template <typename F>
void ExpectError(F f, const std::string& prefix, const std::string& part) {
  try {
    f();
    ADD_FAILURE() << "no error (expected '" << part << "')";
  } catch (const Error& e) {
    const std::string m = e.what();
    EXPECT_EQ(m.rfind(prefix, 0), 0u) << m;
    EXPECT_NE(m.find(part), std::string::npos) << m;
  }
}

TEST(JointWeights, BuiltInFileIsTheSourceFile) {
  const auto file = SourceDir() / "rigs" / "joint_weights.json";
  if (!std::filesystem::exists(file)) GTEST_SKIP() << file << " not found (built from another tree)";
  const auto embedded = EmbeddedFile("rigs/joint_weights.json");
  ASSERT_TRUE(embedded.has_value());
  EXPECT_EQ(ReadFile(file), std::string(*embedded));
}

TEST(JointWeights, BuiltInSetsAreNormalisedAndLeftRightSymmetric) {
  const auto names = BuiltInJointWeightNames();
  EXPECT_EQ(names, (std::vector<std::string>{"uniform", "body-surface", "segment-mass"}));
  for (const auto& name : names) {
    const JointWeights w = BuiltInJointWeights(name);
    EXPECT_EQ(w.name(), name);
    EXPECT_FALSE(w.source().empty());
    double sum = 0, max_relative = 0;
    for (int j = 0; j < kNumJoints; ++j) {
      sum += w.weight(j);
      max_relative = std::max(max_relative, w.relative(j));
      EXPECT_NEAR(w.weight(j), w.weight(Body25MirrorJoint()[j]), 1e-15) << name << " " << Body25JointNames()[j];
    }
    EXPECT_NEAR(sum, 1.0, 1e-15) << name;
    EXPECT_EQ(max_relative, 1.0) << name;
  }
  const JointWeights uniform = BuiltInJointWeights("uniform");
  EXPECT_TRUE(uniform.uniform());
  EXPECT_TRUE(UniformJointWeights().uniform());
  for (int j = 0; j < kNumJoints; ++j) {
    EXPECT_EQ(uniform.relative(j), 1.0);
    EXPECT_DOUBLE_EQ(uniform.weight(j), UniformJointWeights().weight(j));
  }
  EXPECT_FALSE(BuiltInJointWeights("body-surface").uniform());
}

// Each derived set's weights follow from its "segments" by the documented rule: a segment's share
// split equally over its joints, summed per joint, normalised.
TEST(JointWeights, DerivedSetsFollowFromTheirSegments) {
  const auto bytes = EmbeddedFile("rigs/joint_weights.json");
  ASSERT_TRUE(bytes.has_value());
  const auto doc = nlohmann::json::parse(bytes->begin(), bytes->end());
  int derived = 0;
  for (const auto& [name, set] : doc["sets"].items()) {
    if (!set.contains("segments")) continue;
    ++derived;
    std::array<double, kNumJoints> expected{};
    double total = 0;
    for (const auto& [segment, s] : set["segments"].items()) {
      const double share = s["percent"].get<double>();
      total += share;
      ASSERT_FALSE(s["joints"].empty()) << segment;
      for (const auto& joint : s["joints"]) {
        const int j = JointIndex(joint.get<std::string>());
        ASSERT_GE(j, 0) << name << " " << segment << ": " << joint;
        expected[j] += share / static_cast<double>(s["joints"].size());
      }
    }
    const JointWeights w = BuiltInJointWeights(name);
    for (int j = 0; j < kNumJoints; ++j) EXPECT_NEAR(w.weight(j), expected[j] / total, 1e-11) << name << " " << j;
  }
  EXPECT_EQ(derived, 2);
  // The Lund-Browder adult chart sums to 100 %; the de Leva means to 99.995 %.
  double lb = 0;
  for (const auto& [segment, s] : doc["sets"]["body-surface"]["segments"].items()) lb += s["percent"].get<double>();
  EXPECT_NEAR(lb, 100.0, 1e-12);
}

TEST(JointWeights, BodySurfaceGivesTheFaceAndFeetTheirShareOfTheBody) {
  const JointWeights w = BuiltInJointWeights("body-surface");
  // Uniform: 5 face joints = 20 %, 8 foot and ankle joints = 32 %; by surface: 7 % and 14 %.
  EXPECT_NEAR(SumOf(w, {"Nose", "REye", "LEye", "REar", "LEar"}), 0.07, 1e-11);
  EXPECT_NEAR(SumOf(w, {"LBigToe", "LSmallToe", "LHeel", "RBigToe", "RSmallToe", "RHeel", "LAnkle", "RAnkle"}), 0.14, 1e-11);
  EXPECT_NEAR(w.weight(JointIndex("RHip")), (13.0 / 6 * 2 + 2.5 + 4.75) / 100, 1e-11);
}

TEST(JointWeights, UserFileOneSetSeveralSetsAndNormalisation) {
  std::vector<double> raw(kNumJoints, 2.0);
  raw[0] = 0.0;
  raw[8] = 6.0;
  const auto one = WriteDocument("one.json", Document({{"mine", raw}}));
  const JointWeights w = LoadJointWeightsFile(one);
  EXPECT_EQ(w.name(), "mine");
  EXPECT_EQ(w.origin(), one.string());
  EXPECT_EQ(w.source(), "test mine");
  EXPECT_EQ(w.weight(0), 0.0);
  EXPECT_NEAR(w.weight(8), 6.0 / 52.0, 1e-15);
  EXPECT_NEAR(w.weight(1), 2.0 / 52.0, 1e-15);
  EXPECT_EQ(w.relative(8), 1.0);
  EXPECT_NEAR(w.relative(1), 1.0 / 3.0, 1e-15);
  EXPECT_EQ(ResolveJointWeights(one.string()).weight(8), w.weight(8));

  const auto two = WriteDocument("two.json", Document({{"a", raw}, {"b", std::vector<double>(kNumJoints, 1.0)}}));
  ExpectError([&] { LoadJointWeightsFile(two); }, two.string() + ": ", "several");
  EXPECT_TRUE(LoadJointWeightsFile(two, "b").uniform());
  EXPECT_TRUE(ResolveJointWeights(two.string() + "#b").uniform());
  EXPECT_FALSE(ResolveJointWeights(two.string() + "#a").uniform());
  ExpectError([&] { ResolveJointWeights(two.string() + "#c"); }, two.string() + ": ", "no joint-weight set 'c'");
  EXPECT_EQ(ResolveJointWeights("body-surface").name(), "body-surface");
}

TEST(JointWeights, BadFilesAreOneLineErrorsNamingTheFile) {
  const std::vector<double> ok(kNumJoints, 1.0);
  auto bad = ok;
  bad[3] = -0.1;
  const auto negative = WriteDocument("negative.json", Document({{"s", bad}}));
  ExpectError([&] { LoadJointWeightsFile(negative); }, negative.string() + ": ", "RElbow must be a finite number >= 0");
  const auto zero = WriteDocument("zero.json", Document({{"s", std::vector<double>(kNumJoints, 0.0)}}));
  ExpectError([&] { LoadJointWeightsFile(zero); }, zero.string() + ": ", "positive sum");
  const auto short_list = WriteDocument("short.json", Document({{"s", std::vector<double>(24, 1.0)}}));
  ExpectError([&] { LoadJointWeightsFile(short_list); }, short_list.string() + ": ", "needs 25 weights");
  auto doc = nlohmann::json::parse(Document({{"s", ok}}));
  std::swap(doc["sets"]["s"]["weights"][1], doc["sets"]["s"]["weights"][2]);
  const auto order = WriteDocument("order.json", doc.dump());
  ExpectError([&] { LoadJointWeightsFile(order); }, order.string() + ": ", "expected 'Neck' (BODY_25 order)");
  doc["sets"]["s"]["weights"][1] = {"Neck", "heavy"};
  const auto text = WriteDocument("text.json", doc.dump());
  ExpectError([&] { LoadJointWeightsFile(text); }, text.string() + ": ", "[\"joint\", number] pair");
  const auto not_json = WriteDocument("broken.json", "{\"sets\": ");
  ExpectError([&] { LoadJointWeightsFile(not_json); }, not_json.string() + ": ", "not valid JSON");
  const auto no_sets = WriteDocument("nosets.json", "{\"models\": {}}");
  ExpectError([&] { LoadJointWeightsFile(no_sets); }, no_sets.string() + ": ", "no \"sets\"");
  const auto missing = TestDir("joint_weights") / "missing.json";
  ExpectError([&] { LoadJointWeightsFile(missing); }, missing.string() + ": ", "");
  ExpectError([&] { ResolveJointWeights("body-surfac"); }, "body-surfac: ", "neither a built-in set (uniform, body-surface, segment-mass)");
  ExpectError([&] { BuiltInJointWeights("mass"); }, "<built-in rigs/joint_weights.json>: ", "known: uniform, body-surface");
}

TEST(JointWeights, RecordNamesTheSetAndListsTheWeightsInBody25Order) {
  const JointWeights w = BuiltInJointWeights("body-surface");
  const nlohmann::json r = JointWeightsRecord(w);
  EXPECT_EQ(r["name"], "body-surface");
  EXPECT_EQ(r["source"], w.source());
  ASSERT_EQ(r["weights"].size(), 25u);
  for (int j = 0; j < kNumJoints; ++j) {
    EXPECT_EQ(r["weights"][j][0], Body25JointNames()[j]);
    EXPECT_EQ(r["weights"][j][1].get<double>(), w.weight(j));
  }
}

}  // namespace
}  // namespace sbmpd
