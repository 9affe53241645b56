// sbmpd synth: a synthetic 53-camera capture without Blender (for the main job, tests, benchmarks).
#include <cstdio>
#include <memory>

#include "core/cli/command.h"
#include "core/cli/validators.h"
#include "core/cli/config_args.h"
#include "core/io/atomic_file.h"
#include "core/io/output_set.h"
#include "core/io/error.h"
#include "core/synthetic/synthetic.h"

namespace sbmpd::cli {
namespace {

struct Options {
  explicit Options(CLI::App* sub) : config(sub) {}
  ConfigArgs config;
  std::string out;
  int frames = 90, stand = 15, people = 1;
  double noise_px = 2.0, yaw_deg = 0.0;
  uint64_t seed = 1;
  bool distorted = false;
};

int Run(const Options& o) {
  namespace fs = std::filesystem;
  const StudyConfig config = o.config.Resolve();
  const int cameras = config.export_.cameras > 0 ? config.export_.cameras : 53;
  if (cameras < 2 || cameras > 53) throw Error("--cameras", std::to_string(cameras) + " is outside [2, 53] (0 = all 53)");
  if (fs::exists(o.out)) throw Error(o.out, "output folder already exists (remove it first)");
  const fs::path tmp = TemporarySibling(fs::absolute(o.out));
  RemoveStaleTemporaries(tmp.parent_path());  // a folder a killed or interrupted synth left behind
  try {
    const auto cams = MakeStudioRig(o.distorted, cameras);
    const double yaw = o.yaw_deg * 3.14159265358979323846 / 180.0;
    if (o.people == 1) WriteSyntheticCapture(tmp, cams, MakeWalkingSkeleton(o.frames, o.stand, yaw), o.noise_px, o.seed);
    else WriteSyntheticCrowd(tmp, cams, MakeCrowd(o.people, o.frames, o.stand, yaw), o.noise_px, o.seed);
    fs::rename(tmp, o.out);
  } catch (...) {
    std::error_code ec;
    fs::remove_all(tmp, ec);
    throw;
  }
  if (o.people == 1) std::printf("synth: %d frames x %d cameras -> %s\n", o.frames, cameras, o.out.c_str());
  else std::printf("synth: %d performers x %d frames x %d cameras -> %s\n", o.people, o.frames, cameras, o.out.c_str());
  return 0;
}

const CommandRegistrar reg("synth", "Write a synthetic capture (rig, walking skeleton, noisy OpenPose JSON) without Blender",
  [](CLI::App* sub) -> Runner {
    auto o = std::make_shared<Options>(sub);
    sub->add_option("-o,--out", o->out, "Output folder (must not exist)")->required();
    sub->add_option("--frames", o->frames, "Frames (30 fps)")->capture_default_str()->check(IntegerRange(1, 1000000));
    sub->add_option("--stand-frames", o->stand, "Standing frames before the walk")->capture_default_str()->check(IntegerRange(0, 1000000));
    o->config.Bind("--cameras", "export.cameras", "Cameras kept, by the rule in rigs/studio53.json (0 = all 53)");
    sub->add_option("--noise-px", o->noise_px, "Gaussian pixel noise sigma")->capture_default_str()->check(FiniteRange(0, 1e4));
    sub->add_option("--yaw-deg", o->yaw_deg, "Start angle on the walking circle")->capture_default_str()->check(FiniteRange(-1e6, 1e6));
    sub->add_option("--seed", o->seed, "Noise seed")->capture_default_str();
    sub->add_flag("--distorted", o->distorted, "Give the cameras lens distortion");
    sub->add_option("--people", o->people,
                    "Performers (1-3): concentric circles of 0.8, 1.25, 1.7 m walked in alternate directions, so "
                    "they pass 0.45 m apart; several people per view's JSON, landmarks_<k>.csv each (docs/formats.md)")
        ->capture_default_str()
        ->check(IntegerRange(1, 3));
    return [o] { return Run(*o); };
  });

}  // namespace
}  // namespace sbmpd::cli
