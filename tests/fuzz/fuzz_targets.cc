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

namespace sbmpd {
namespace {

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
