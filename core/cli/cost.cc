// sbmpd cost: frames to mesh for a playlist against all captured frames (method.md section 7).
#include <cstdio>
#include <memory>

#include <nlohmann/json.hpp>

#include "core/cli/command.h"
#include "core/cli/config_args.h"
#include "core/matching/playlist.h"

namespace sbmpd::cli {
namespace {

struct Options {
  explicit Options(CLI::App* sub) : config(sub) {}
  ConfigArgs config;
  std::string playlist;
  bool json = false;
};

int Run(const Options& o) {
  const StudyConfig config = o.config.Resolve();
  const MeshingCost m = ComputeMeshingCost(ReadPlaylistJson(o.playlist), config.matching.cost_per_frame);
  if (o.json) {
    nlohmann::json j = nlohmann::json::parse(MeshingCostJson(m));
    j["config"] = StudyConfigJson(config);
    PrintJson(j);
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
    auto o = std::make_shared<Options>(sub);
    sub->add_option("PLAYLIST", o->playlist, "Playlist JSON (sbmpd compose -o)")->required();
    o->config.Bind("--cost-per-frame", "matching.cost_per_frame");
    sub->add_flag("--json", o->json, "Print JSON");
    return [o] { return Run(*o); };
  });

}  // namespace
}  // namespace sbmpd::cli
