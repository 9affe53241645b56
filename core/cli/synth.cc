// sbmpd synth: a synthetic 53-camera capture without Blender (for the main job, tests, benchmarks).
#include <cstdio>
#include <memory>

#include "core/cli/command.h"
#include "core/io/atomic_file.h"
#include "core/io/error.h"
#include "core/synthetic/synthetic.h"

namespace sbmpd::cli {
namespace {

struct Options {
  std::string out;
  int frames = 90, stand = 15, cameras = 53;
  double noise_px = 2.0, yaw_deg = 0.0;
  uint64_t seed = 1;
  bool distorted = false;
};

int Run(const Options& o) {
  namespace fs = std::filesystem;
  if (fs::exists(o.out)) throw Error(o.out, "output folder already exists (remove it first)");
  const fs::path tmp = TemporarySibling(fs::absolute(o.out));
  try {
    const auto cams = MakeStudioRig(o.distorted, o.cameras);
    const auto poses = MakeWalkingSkeleton(o.frames, o.stand, o.yaw_deg * 3.14159265358979323846 / 180.0);
    WriteSyntheticCapture(tmp, cams, poses, o.noise_px, o.seed);
    fs::rename(tmp, o.out);
  } catch (...) {
    std::error_code ec;
    fs::remove_all(tmp, ec);
    throw;
  }
  std::printf("synth: %d frames x %d cameras -> %s\n", o.frames, o.cameras, o.out.c_str());
  return 0;
}

const CommandRegistrar reg("synth", "Write a synthetic capture (rig, walking skeleton, noisy OpenPose JSON) without Blender",
  [](CLI::App* sub) -> Runner {
    auto o = std::make_shared<Options>();
    sub->add_option("-o,--out", o->out, "Output folder (must not exist)")->required();
    sub->add_option("--frames", o->frames, "Frames (30 fps)")->capture_default_str()->check(CLI::Range(1, 1000000));
    sub->add_option("--stand-frames", o->stand, "Standing frames before the walk")->capture_default_str()->check(CLI::NonNegativeNumber);
    sub->add_option("--cameras", o->cameras, "Cameras kept, spread over the 53")->capture_default_str()->check(CLI::Range(2, 53));
    sub->add_option("--noise-px", o->noise_px, "Gaussian pixel noise sigma")->capture_default_str()->check(CLI::NonNegativeNumber);
    sub->add_option("--yaw-deg", o->yaw_deg, "Start angle on the walking circle")->capture_default_str();
    sub->add_option("--seed", o->seed, "Noise seed")->capture_default_str();
    sub->add_flag("--distorted", o->distorted, "Give the cameras lens distortion");
    return [o] { return Run(*o); };
  });

}  // namespace
}  // namespace sbmpd::cli
