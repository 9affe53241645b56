#include "core/pipeline/compare.h"

#include <gtest/gtest.h>

#include <fstream>
#include <string>

#include "core/io/error.h"
#include "core/io/test_dirs.h"

namespace sbmpd {
namespace {

std::string ErrorOf(const std::filesystem::path& path) {
  try {
    ReadClipBlocks(path);
  } catch (const Error& e) {
    return e.what();
  }
  return "";
}

// The evaluation's clips are a clip set (one range convention: frame counts laid end to end), as
// `sbmpd tgt --clips` writes it; a clip of no frames, a duplicate name or an empty set is refused.
TEST(ClipBlocks, AClipSetsFramesLaidEndToEnd) {
  const std::filesystem::path dir = FreshTestDir("clip_blocks");
  std::ofstream(dir / "ok.json") << R"({"clips": [{"name": "x", "source": "x.npy", "frames": 5}, {"name": "y", "frames": 4}]})";
  std::ofstream(dir / "empty_clip.json") << R"({"clips": [{"name": "x", "frames": 5}, {"name": "y", "frames": 0}]})";
  std::ofstream(dir / "twice.json") << R"({"clips": [{"name": "x", "frames": 5}, {"name": "x", "frames": 4}]})";
  std::ofstream(dir / "none.json") << R"({"clips": []})";
  std::ofstream(dir / "bad.json") << "{not json";
  const std::vector<ClipBlock> blocks = ReadClipBlocks(dir / "ok.json");
  ASSERT_EQ(blocks.size(), 2u);
  EXPECT_EQ(blocks[0].name, "x");
  EXPECT_EQ(blocks[0].begin, 0);
  EXPECT_EQ(blocks[1].name, "y");
  EXPECT_EQ(blocks[1].begin, 5);
  EXPECT_EQ(blocks[1].end, 9);
  EXPECT_NE(ErrorOf(dir / "empty_clip.json").find("clip 'y' has no frames"), std::string::npos);
  EXPECT_NE(ErrorOf(dir / "twice.json").find("duplicate name"), std::string::npos);
  EXPECT_NE(ErrorOf(dir / "none.json").find("no clips"), std::string::npos) << ErrorOf(dir / "none.json");
  EXPECT_NE(ErrorOf(dir / "bad.json").find("bad.json"), std::string::npos);
  EXPECT_NE(ErrorOf(dir / "missing.json").find("missing.json"), std::string::npos);
}

}  // namespace
}  // namespace sbmpd
