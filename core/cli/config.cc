// sbmpd config: the resolved study config (sbmpd.toml's defaults, a --config file laid over them).
#include <cstdio>
#include <memory>

#include <nlohmann/json.hpp>

#include "core/cli/command.h"
#include "core/io/json_file.h"
#include "core/cli/config_args.h"
#include "core/io/atomic_file.h"

namespace sbmpd::cli {
namespace {

struct Options {
  explicit Options(CLI::App* sub) : config(sub) {}
  ConfigArgs config;
  std::string output;
  bool json = false;
};

int Run(const Options& o) {
  const StudyConfig config = o.config.Resolve();
  const std::string text = o.json ? DumpJson(StudyConfigJson(config)) + "\n" : StudyConfigToml(config);
  if (!o.output.empty()) WriteFileAtomic(o.output, text);
  else std::fputs(text.c_str(), stdout);
  return 0;
}

const CommandRegistrar reg("config", "Print the resolved study config (every method parameter) as TOML, to copy and edit",
  [](CLI::App* sub) -> Runner {
    auto o = std::make_shared<Options>(sub);
    sub->footer(
        "Without --config: the built-in defaults (the repository's sbmpd.toml). With it: that file laid over\n"
        "the defaults, checked (unknown keys, types and ranges are errors). Any command takes --config.");
    sub->add_option("-o,--output", o->output, "Write to this file instead of stdout");
    sub->add_flag("--json", o->json, "JSON instead of TOML (as recorded in every command's JSON output)");
    return [o] { return Run(*o); };
  });

}  // namespace
}  // namespace sbmpd::cli
