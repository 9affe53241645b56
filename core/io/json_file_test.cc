#include "core/io/json_file.h"

#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <iterator>
#include <string>
#include <string_view>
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

// Written piece by piece, a batch of element chunks at a time (300,000 elements: 74 chunks of
// 4096, three batches), the text is DumpJsonFilled's; WriteTextFile writes it to a file, and a
// file that cannot be created is an error naming the output.
TEST(JsonFile, WriteJsonFilledInPiecesIsDumpJsonFilled) {
  const nlohmann::json doc = {{"format", "x"}, {"cuts", nlohmann::json::array()}, {"after", 1}};
  const std::vector<JsonArrayFill> fills = {{"cuts", 300000, Element}};
  std::string pieces;
  size_t writes = 0;
  WriteJsonFilled(doc, fills, [&](std::string_view p) {
    pieces.append(p);
    ++writes;
  });
  EXPECT_EQ(pieces, DumpJsonFilled(doc, fills));
  EXPECT_GT(writes, 70u);  // one a chunk, never the whole array at once
  const auto dir = std::filesystem::temp_directory_path() / ("sbmpd_json_pieces_" + std::to_string(::getpid()));
  std::filesystem::create_directories(dir);
  WriteTextFile(dir / "doc.json", "doc.json", [&](const TextSink& write) { WriteJsonFilled(doc, fills, write); });
  std::ifstream in(dir / "doc.json", std::ios::binary);
  const std::string back((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  EXPECT_EQ(back, pieces);
  EXPECT_THROW(WriteTextFile(dir / "no_such_folder" / "doc.json", "doc.json", [&](const TextSink& write) { write("x"); }), Error);
  std::filesystem::remove_all(dir);
}

}  // namespace
}  // namespace sbmpd
