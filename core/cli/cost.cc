// sbmpd cost: frames to mesh for a playlist against all captured frames (method.md section 7).
#include <cstdio>
#include <memory>

#include "core/cli/command.h"
#include "core/matching/playlist.h"

namespace sbmpd::cli {
namespace {

struct Options {
  std::string playlist;
  double cost_per_frame = 1.0;
  bool json = false;
};

int Run(const Options& o) {
  const MeshingCost m = ComputeMeshingCost(ReadPlaylistJson(o.playlist), o.cost_per_frame);
  if (o.json) {
    PrintJson(MeshingCostJson(m));
    return 0;
  }
  for (const auto& c : m.clips)
    std::printf("  %-24s %6lld of %6lld frames to mesh\n", c.name.c_str(), static_cast<long long>(c.meshed),
                static_cast<long long>(c.captured));
  std::printf("mesh everything: %lld frames, cost %.6g\n", static_cast<long long>(m.captured_frames), m.captured_cost);
  std::printf("mesh the playlist: %lld frames (output %lld frames + blend margins), cost %.6g\n",
              static_cast<long long>(m.meshed_frames), static_cast<long long>(m.output_frames), m.meshed_cost);
  std::printf("ratio: %.2fx\n", m.ratio);
  return 0;
}

const CommandRegistrar reg("cost", "Meshing cost of a playlist: frames used (plus blend margins) vs all frames captured",
  [](CLI::App* sub) -> Runner {
    auto o = std::make_shared<Options>();
    sub->add_option("PLAYLIST", o->playlist, "Playlist JSON (sbmpd compose -o)")->required();
    sub->add_option("--cost-per-frame", o->cost_per_frame, "Meshing cost of one frame (any unit)")->capture_default_str()->check(CLI::NonNegativeNumber);
    sub->add_flag("--json", o->json, "Print JSON");
    return [o] { return Run(*o); };
  });

}  // namespace
}  // namespace sbmpd::cli
