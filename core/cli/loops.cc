// sbmpd loops: the best loops within each clip (a cut back within the clip).
#include <cmath>
#include <cstdio>
#include <memory>

#include <nlohmann/json.hpp>

#include "core/cli/clip_cut_args.h"
#include "core/cli/command.h"
#include "core/cli/validators.h"
#include "core/pipeline/options.h"
#include "core/io/error.h"
#include "core/matching/clip_set.h"
#include "core/matching/loops.h"

namespace sbmpd::cli {
namespace {

struct Options {
  explicit Options(CLI::App* sub)
      : cut(sub, "Skeleton CSVs (clip names = file stems)", "Clip set JSON instead of CSVs") {}
  ClipCutArgs cut;
  int top = 5;
  bool json = false;
};

int Run(const Options& o) {
  const StudyConfig config = o.cut.config.Resolve();
  const MatchingConfig& mc = config.matching;
  const ClipSet set = o.cut.Load(config);
  const CutSearchResult found = o.cut.FindCuts(set, config, "loops", !o.json);
  nlohmann::json clips = nlohmann::json::array();
  for (size_t c = 0; c < set.clips.size(); ++c) {
    const double fps = set.clips[c].fps;
    const LoopOptions lo = ToLoopOptions(mc, fps, o.top);
    nlohmann::json loops = nlohmann::json::array();
    for (const Loop& l : FindLoops(found.cuts, static_cast<int>(c), lo))
      loops.push_back({{"first", l.first}, {"last", l.last}, {"frames", l.length()}, {"seconds", l.length() / fps},
                       {"cost", l.cost}, {"distance_m", l.distance_m},
                       {"cut", {{"from", l.last}, {"to", l.first - 1}}}});
    clips.push_back({{"clip", set.clips[c].name}, {"fps", fps}, {"frames", set.clips[c].frames}, {"loops", loops}});
  }
  const nlohmann::json j = {{"format", "sbmpd-loops"}, {"version", 1}, {"window_m", config.similarity.window_m},
                            {"threshold", mc.threshold}, {"min_length_s", mc.loop_min_s},
                            {"max_length_s", mc.loop_max_s <= 0 ? nlohmann::json() : nlohmann::json(mc.loop_max_s)},
                            {"max_filtered_distance_m", found.max_filtered_distance_m}, {"clips", clips},
                            {"config", StudyConfigJson(config)}};
  if (o.json) {
    PrintJson(j);
    return 0;
  }
  for (const auto& c : clips) {
    std::printf("%s: %zu loops\n", c["clip"].get<std::string>().c_str(), c["loops"].size());
    for (const auto& l : c["loops"])
      std::printf("  frames %5lld .. %5lld  (%4lld frames, %.2f s)  cost %.4f\n",
                  static_cast<long long>(l["first"].get<int64_t>()), static_cast<long long>(l["last"].get<int64_t>()),
                  static_cast<long long>(l["frames"].get<int64_t>()), l["seconds"].get<double>(), l["cost"].get<double>());
  }
  return 0;
}

const CommandRegistrar reg("loops", "Best loops within each clip (a cut back to an earlier frame), between a minimum and maximum length",
  [](CLI::App* sub) -> Runner {
    auto o = std::make_shared<Options>(sub);
    sub->footer("A loop first..last plays those frames over and over: the cut last -> first - 1 of `sbmpd matchpoints`.\n"
                "Scores are normalised over the whole clip set given.");
    o->cut.config.Bind("--min-length", "matching.loop_min_s");
    o->cut.config.Bind("--max-length", "matching.loop_max_s");
    sub->add_option("--top", o->top, "Loops per clip (0 = all)")->capture_default_str()->check(IntegerRange(0, 1000000));
    sub->add_flag("--json", o->json, "Print JSON");
    return [o] { return Run(*o); };
  });

}  // namespace
}  // namespace sbmpd::cli
