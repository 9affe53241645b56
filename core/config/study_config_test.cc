#include "core/config/study_config.h"

#include <gtest/gtest.h>

#include <nlohmann/json.hpp>

#include "core/io/atomic_file.h"
#include "core/io/embedded_files.h"
#include "core/io/error.h"
#include "core/io/test_dirs.h"

namespace sbmpd {
namespace {

std::filesystem::path WriteConfig(const std::string& name, const std::string& text) {
  const auto path = TestDir("study_config") / name;
  WriteFileAtomic(path, text);
  return path;
}

void ExpectLoadError(const std::string& text, const std::string& needle) {
  const auto path = WriteConfig("bad.toml", text);
  try {
    LoadStudyConfig(path);
    FAIL() << "accepted: " << text;
  } catch (const Error& e) {
    const std::string what = e.what();
    EXPECT_EQ(what.rfind(path.string() + ": ", 0), 0u) << what;  // names the file first
    EXPECT_NE(what.find(needle), std::string::npos) << what;
  }
}

TEST(StudyConfig, DefaultsAreTheRepositoryFile) {
  // The library's defaults are sbmpd.toml, byte for byte (one place for every default).
  EXPECT_EQ(ReadFile(SourceDir() / "sbmpd.toml"), std::string(EmbeddedFile("sbmpd.toml").value()));
  const StudyConfig& d = DefaultStudyConfig();
  StudyConfig from_file;
  ApplyStudyConfigToml(ReadFile(SourceDir() / "sbmpd.toml"), "file", true, &from_file);
  from_file.source = d.source;
  EXPECT_EQ(StudyConfigJson(d), StudyConfigJson(from_file));
  EXPECT_EQ(d.similarity.window_m, 2);  // the poster's temporal window (method.md section 5)
  EXPECT_EQ(d.triangulation.min_confidence, 0.3);
  EXPECT_EQ(d.evaluation.tgt_threshold, 0.3);
}

TEST(StudyConfig, FileOverridesOnlyItsKeys) {
  const auto path = WriteConfig("partial.toml", "[similarity]\nwindow_m = 3\n[matching]\nthreshold = 0.2\n");
  const StudyConfig c = LoadStudyConfig(path);
  EXPECT_EQ(c.similarity.window_m, 3);
  EXPECT_EQ(c.matching.threshold, 0.2);
  EXPECT_EQ(c.triangulation.min_confidence, DefaultStudyConfig().triangulation.min_confidence);
  EXPECT_EQ(c.evaluation.tgt_window_m, DefaultStudyConfig().evaluation.tgt_window_m);
  EXPECT_EQ(c.source, path.string());
  EXPECT_EQ(StudyConfigJson(c)["similarity"]["window_m"], 3);
}

TEST(StudyConfig, IntegerAcceptedForFloat) {
  const auto path = WriteConfig("int.toml", "[triangulation]\nmax_reprojection_px = 15\n");
  EXPECT_EQ(LoadStudyConfig(path).triangulation.max_reprojection_px, 15.0);
}

TEST(StudyConfig, TomlRoundTrip) {
  StudyConfig c = DefaultStudyConfig();
  c.similarity.window_m = 4;
  c.similarity.joint_weights = "my \"weights\".json";
  c.matching.threshold = 0.1 + 0.2;  // not exactly representable in short form
  c.triangulation.weight_by_confidence = true;
  const auto path = WriteConfig("round.toml", StudyConfigToml(c));
  StudyConfig back = LoadStudyConfig(path);
  back.source = c.source;
  EXPECT_EQ(StudyConfigJson(back), StudyConfigJson(c));
}

TEST(StudyConfig, ErrorsNameTheFileAndKey) {
  ExpectLoadError("[similarity]\nwindow = 3\n", "unknown key 'window' in [similarity]");
  ExpectLoadError("[simlarity]\nwindow_m = 3\n", "unknown section [simlarity]");
  ExpectLoadError("[similarity]\nwindow_m = 2.5\n", "[similarity] window_m: expected an integer");
  ExpectLoadError("[similarity]\nwindow_m = 1000\n", "window_m = 1000 is outside [0, 100]");
  ExpectLoadError("[matching]\nthreshold = nan\n", "not a finite number");
  ExpectLoadError("[matching]\nthreshold = 1.5\n", "is outside [0, 1]");
  ExpectLoadError("[matching]\nthreshold = \"low\"\n", "expected a number");
  ExpectLoadError("[similarity]\nalign = 1\n", "expected true or false");
  ExpectLoadError("[similarity]\njoint_weights = 3\n", "expected a string");
  ExpectLoadError("similarity = 3\n", "must be a table");
  ExpectLoadError("[similarity\n", "line 1: TOML syntax error");
}

TEST(StudyConfig, DefaultsFileMustBeComplete) {
  StudyConfig c;
  try {
    ApplyStudyConfigToml("[similarity]\nwindow_m = 2\n", "defaults", /*require_all=*/true, &c);
    FAIL();
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("defaults: [triangulation] min_confidence: missing"), std::string::npos)
        << e.what();
  }
}

TEST(StudyConfig, CheckRejectsNaN) {
  StudyConfig c = DefaultStudyConfig();
  c.matching.threshold = std::nan("");
  EXPECT_THROW(CheckStudyConfig(c, "here"), Error);
}

}  // namespace
}  // namespace sbmpd
