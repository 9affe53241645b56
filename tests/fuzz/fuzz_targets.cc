// libFuzzer targets, one per reader of untrusted input (issue 12). Each is built as its own
// executable with -DSBMPD_FUZZ_TARGET=<name> (tests/fuzz/CMakeLists.txt). A reader may reject its
// input only with sbmpd::Error (a one-line message, checked here to be printable); anything else
// (a crash, a sanitizer report, another exception, a message with a raw control byte) is a bug.
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <cstdio>
#include <string>

#include "core/camera/calibration.h"
#include "core/groundtruth/gltf_skin.h"
#include "core/io/error.h"
#include "core/io/npy.h"
#include "core/keypoints/keypoint_model.h"
#include "core/keypoints/openpose_json.h"
#include "core/matching/clip_set.h"
#include "core/matching/composition.h"
#include "core/matching/playlist.h"
#include "core/matching/test_clips.h"
#include "core/skeleton/skeleton.h"
#include "core/skeleton/trc.h"
#if defined(SBMPD_FUZZ_library)
#include <sqlite3.h>
#include <unistd.h>

#include <algorithm>

#include <cstring>
#include <filesystem>

#include "core/config/study_config.h"
#include "core/library/library.h"
#include "core/library/queries.h"
#include "core/pipeline/compose.h"
#include "core/synthetic/synthetic.h"
#endif

namespace sbmpd {
namespace {

#if defined(SBMPD_FUZZ_library)
// The take library's read path on rows built from fuzzed bytes: a small library (two takes, one
// labelled) made once, copied for each input, its rows overwritten by the input's edits
// (records [op][length][bytes], at most 8; op selects the table and column), then read back as
// every library command reads it. Anything but sbmpd::Error is a bug (issue 25: damaged rows
// crashed compose, overflowed a buffer, turned every cost into 0).
std::filesystem::path LibraryTemplate() {
  static const std::filesystem::path lib = [] {
    const std::filesystem::path dir =
        std::filesystem::temp_directory_path() / ("sbmpd_fuzz_library_" + std::to_string(::getpid()));
    std::filesystem::create_directories(dir);
    const std::filesystem::path path = dir / "template.sbmpdlib";
    std::filesystem::remove(path);
    TakeLibrary::Create(path, ResolveStudyConfig({}));
    TakeLibrary library(path, true);
    for (const auto& [name, yaw] : {std::pair<const char*, double>{"a", 0.0}, {"b", 1.0}}) {
      SkeletonSequence s;
      s.poses = MakeWalkingSkeleton(40, 5, yaw);
      for (size_t f = 0; f < s.poses.size(); ++f) s.frame_numbers.push_back(static_cast<long long>(f));
      const std::filesystem::path csv = dir / (std::string(name) + ".csv");
      WriteSkeletonCsv(csv, s);
      NewTake t;
      t.skeleton_path = csv;
      if (std::string(name) == "a") t.labels["walk"] = {{5, 30}};
      else t.labels["stop"] = {{20, 39}};
      library.Add(t, ResolveStudyConfig({}));
    }
    return path;
  }();
  return lib;
}

void Edit(sqlite3* db, uint8_t op, const std::string& bytes) {
  static const char* const kSql[] = {
      "UPDATE takes SET labels = ?1 WHERE id = (SELECT MIN(id) FROM takes)",
      "UPDATE takes SET name = ?1 WHERE id = (SELECT MAX(id) FROM takes)",
      "UPDATE takes SET frames = ?2 WHERE id = (SELECT MIN(id) FROM takes)",
      "UPDATE takes SET fps = ?3 WHERE id = (SELECT MAX(id) FROM takes)",
      "UPDATE meta SET value = ?1 WHERE key = 'similarity'",
      "UPDATE blocks SET minima = ?4 WHERE rowid = (SELECT MIN(rowid) FROM blocks WHERE minima_count > 0)",
      "UPDATE blocks SET max_filtered_m = ?3 WHERE rowid = (SELECT MAX(rowid) FROM blocks)",
      "UPDATE blocks SET min_m = ?3 WHERE rowid = (SELECT MIN(rowid) FROM blocks)",
      "UPDATE blocks SET minima_count = ?2 WHERE rowid = (SELECT MIN(rowid) FROM blocks WHERE minima_count > 0)",
      "UPDATE skeletons SET poses = ?4 WHERE take = (SELECT MIN(id) FROM takes)",
      "UPDATE meta SET value = ?1 WHERE key = 'version'",
      "UPDATE takes SET labels = ?1 WHERE id = (SELECT MAX(id) FROM takes)",
  };
  sqlite3_stmt* st = nullptr;
  if (sqlite3_prepare_v2(db, kSql[op % (sizeof(kSql) / sizeof(kSql[0]))], -1, &st, nullptr) != SQLITE_OK) return;
  int64_t i = 0;
  double d = 0;
  std::memcpy(&i, bytes.data(), std::min(bytes.size(), sizeof i));
  std::memcpy(&d, bytes.data(), std::min(bytes.size(), sizeof d));
  sqlite3_bind_text(st, 1, bytes.data(), static_cast<int>(bytes.size()), SQLITE_TRANSIENT);
  sqlite3_bind_int64(st, 2, i);
  sqlite3_bind_double(st, 3, d);
  sqlite3_bind_blob(st, 4, bytes.data(), static_cast<int>(bytes.size()), SQLITE_TRANSIENT);
  sqlite3_step(st);
  sqlite3_finalize(st);
}

void FuzzLibraryRead(const std::string& in) {
  const std::filesystem::path tmpl = LibraryTemplate();
  const std::filesystem::path lib = tmpl.parent_path() / "input.sbmpdlib";
  for (const char* suffix : {"", "-wal", "-shm"}) std::filesystem::remove(lib.string() + suffix);
  std::filesystem::copy_file(tmpl, lib);
  sqlite3* db = nullptr;
  if (sqlite3_open(lib.c_str(), &db) != SQLITE_OK) std::abort();
  size_t at = 0;
  for (int k = 0; k < 8 && at + 2 <= in.size(); ++k) {
    const uint8_t op = static_cast<uint8_t>(in[at]);
    const size_t n = std::min(static_cast<size_t>(static_cast<uint8_t>(in[at + 1])), in.size() - at - 2);
    Edit(db, op, in.substr(at + 2, n));
    at += 2 + n;
  }
  sqlite3_close(db);
  const StudyConfig config = ResolveStudyConfig({});
  const TakeLibrary library(lib, false);
  library.Takes();
  library.IntegrityProblems();
  const LibraryRead read = ReadLibraryCuts(lib, config);
  ComposePlaylist(read.set, read.found.cuts, ParseScript("walk -> stop"), "walk -> stop", read.config);
}
#endif

// A small clip set for composing fuzzed scripts against.
const ClipSet& ScriptClips() {
  static const ClipSet set = StartWalkStop();
  return set;
}

void RunOne(const std::string& in) {
  const std::string src = "fuzz-input";
#if defined(SBMPD_FUZZ_calibration)
  ParseCalibrationToml(in, src);
#elif defined(SBMPD_FUZZ_openpose)
  ParseOpenPoseJson(in, src, 25);
#elif defined(SBMPD_FUZZ_keypoint_models)
  for (const auto& [name, model] : ParseKeypointModels(in, src)) MapToBody25(model, PersonKeypoints(model.keypoints.size()));
#elif defined(SBMPD_FUZZ_skeleton_csv)
  ParseSkeletonCsv(in, src);
#elif defined(SBMPD_FUZZ_trc)
  SkeletonFromTrc(ParseTrc(in, src));
#elif defined(SBMPD_FUZZ_npy)
  ParseNpy(in, src);
#elif defined(SBMPD_FUZZ_glb)
  ParseVerticesGltf(in, src, false, "/nonexistent-fuzz-dir", 30.0, 2);
#elif defined(SBMPD_FUZZ_clip_set)
  ParseClipSet(in, src, "/nonexistent-fuzz-dir", false);
#elif defined(SBMPD_FUZZ_playlist)
  const Playlist p = ParsePlaylistJson(in, src);
  PlaylistJson(p);
  PlaylistCsv(p);
  MeshingCostJson(ComputeMeshingCost(p, 1.0));
#elif defined(SBMPD_FUZZ_library)
  FuzzLibraryRead(in);
#elif defined(SBMPD_FUZZ_script)
  ComposeOptions o;
  o.max_states = 200000;  // keep one input's search small
  Compose(ScriptClips(), {}, ParseScript(in, src), o, in);
#else
#error "define SBMPD_FUZZ_<target>"
#endif
}

}  // namespace
}  // namespace sbmpd

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string in(reinterpret_cast<const char*>(data), size);
  try {
    sbmpd::RunOne(in);
  } catch (const sbmpd::Error& e) {
    for (const char* c = e.what(); *c; ++c) {
      const unsigned char u = static_cast<unsigned char>(*c);
      if (u < 0x20 || u == 0x7F) {
        std::fprintf(stderr, "error message with a control byte: %s\n", sbmpd::Printable(e.what()).c_str());
        std::abort();
      }
    }
    if (!sbmpd::IsValidUtf8(e.what())) {
      std::fprintf(stderr, "error message that is not UTF-8: %s\n", sbmpd::Printable(e.what()).c_str());
      std::abort();
    }
  }
  return 0;
}
