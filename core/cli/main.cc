// sbmpd: the command-line front end. Each subcommand lives in its own file (see command.h).
#include <algorithm>
#include <cstdio>
#include <iostream>
#include <map>

#include "core/cli/command.h"
#include "core/io/error.h"

namespace sbmpd::cli {

std::vector<CommandInfo>& Commands() {
  static std::vector<CommandInfo> commands;
  return commands;
}

void PrintJson(const std::string& json_text) { std::cout << json_text << std::endl; }

}  // namespace sbmpd::cli

int main(int argc, char** argv) {
  using namespace sbmpd::cli;
  CLI::App app{"sbmpd: skeleton-based match point detection for free-viewpoint video"};
  app.set_version_flag("--version", std::string("sbmpd ") + SBMPD_VERSION);
  app.require_subcommand(1);
  auto commands = Commands();
  std::sort(commands.begin(), commands.end(), [](const auto& a, const auto& b) { return a.name < b.name; });
  std::map<CLI::App*, std::pair<std::string, Runner>> runners;
  for (const auto& c : commands) {
    CLI::App* sub = app.add_subcommand(c.name, c.description);
    runners[sub] = {c.name, c.setup(sub)};
  }
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e);
  }
  for (auto& [sub, entry] : runners) {
    if (!sub->parsed()) continue;
    try {
      return entry.second();
    } catch (const sbmpd::Error& e) {
      std::fprintf(stderr, "sbmpd %s: error: %s\n", entry.first.c_str(), e.what());
      return 1;
    } catch (const std::exception& e) {
      std::fprintf(stderr, "sbmpd %s: internal error: %s\n", entry.first.c_str(), e.what());
      return 3;
    }
  }
  return 1;
}
