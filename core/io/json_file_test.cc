#include "core/io/json_file.h"

#include <gtest/gtest.h>

#include <string>
#include <vector>

#include "core/io/error.h"

namespace sbmpd {
namespace {

nlohmann::json Element(size_t k) { return {{"k", k}, {"name", "cut " + std::to_string(k)}, {"cost", 0.5 * k}}; }

// The filled dump parses to the document with the arrays filled as element(k) gives them, at any
// depth, across the parallel chunks (10,000 elements: three), empty fills included.
TEST(JsonFile, DumpJsonFilledIsTheFilledDocument) {
  nlohmann::json doc = {{"format", "x"}, {"top", nlohmann::json::array()},
                        {"check", {{"a", 1}, {"deep", nlohmann::json::array()}, {"none", nlohmann::json::array()}}},
                        {"after", {1, 2, 3}}};
  const std::string text = DumpJsonFilled(doc, {{"deep", 10000, Element}, {"top", 3, Element}, {"none", 0, Element}});
  nlohmann::json want = doc;
  for (size_t k = 0; k < 10000; ++k) want["check"]["deep"].push_back(Element(k));
  for (size_t k = 0; k < 3; ++k) want["top"].push_back(Element(k));
  EXPECT_EQ(nlohmann::json::parse(text), want);
  // One element a line, indented below its key.
  EXPECT_NE(text.find("\"deep\": [\n      {\"cost\":0.0,\"k\":0,\"name\":\"cut 0\"},\n      {"), std::string::npos)
      << text.substr(0, 400);
  // No fills: the plain dump.
  EXPECT_EQ(DumpJsonFilled(doc, {}), DumpJson(doc));
}

TEST(JsonFile, DumpJsonFilledRefusesAnArrayThatIsNotThereOnce) {
  const nlohmann::json doc = {{"a", nlohmann::json::array()}, {"b", {{"a", nlohmann::json::array()}}}};
  EXPECT_THROW(DumpJsonFilled(doc, {{"a", 1, Element}}), Error);        // twice
  EXPECT_THROW(DumpJsonFilled(doc, {{"missing", 1, Element}}), Error);  // absent
}

}  // namespace
}  // namespace sbmpd
