// sbmpd: the command-line front end. Each subcommand lives in its own file (see command.h).
#include <algorithm>
#include <cerrno>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <iostream>
#include <map>
#include <string_view>

#include <nlohmann/json.hpp>

#include "core/cli/command.h"
#include "core/io/error.h"
#include "core/io/interrupt.h"
#include "core/io/json_file.h"

namespace sbmpd::cli {

std::vector<CommandInfo>& Commands() {
  static std::vector<CommandInfo> commands;
  return commands;
}

void PrintJson(const std::string& json_text) { std::cout << json_text << std::endl; }
void PrintJson(const nlohmann::json& json) { PrintJson(DumpJson(json)); }
void PrintJson(const std::function<void(const TextSink&)>& produce) {
  produce([](std::string_view piece) { std::cout.write(piece.data(), static_cast<std::streamsize>(piece.size())); });
  std::cout << std::endl;
}

namespace {

// "calibrate, compose, cost, ..." : the subcommands, for messages.
std::string CommandList(const std::vector<CommandInfo>& commands) {
  std::string out;
  for (const auto& c : commands) out += (out.empty() ? "" : ", ") + c.name;
  return out;
}

}  // namespace

// Flushes and closes standard output; a write that failed on the way (a full disk, /dev/full, a
// closed pipe) is an error of the command: one line, exit 1. Without it such a run exits 0 with
// its output cut short.
int FinishStdout(const std::string& command) {
  std::cout.flush();
  const bool failed = !std::cout || std::ferror(stdout) != 0 || std::fflush(stdout) != 0;
  const int err = errno;
  const bool close_failed = std::fclose(stdout) != 0;
  if (!failed && !close_failed) return 0;
  std::fprintf(stderr, "sbmpd %s: error: %s\n", command.c_str(),
               sbmpd::Error("standard output", std::string("write failed: ") + std::strerror(failed ? err : errno)).what());
  return 1;
}

}  // namespace sbmpd::cli

int main(int argc, char** argv) {
  using namespace sbmpd::cli;
  sbmpd::RemoveTemporariesOnInterrupt();  // Ctrl-C leaves no partial output and no temporary
  CLI::App app{"sbmpd: skeleton-based match point detection for free-viewpoint video"};
  app.set_version_flag("--version", std::string("sbmpd ") + SBMPD_VERSION);
  app.require_subcommand(1);
  // Parse errors in one line, naming the command, as every other error (CLI11's default adds a
  // second line). Set before the subcommands are added: they copy it.
  app.failure_message([](const CLI::App* a, const CLI::Error& e) {
    const auto subs = a->get_subcommands();
    const std::string cmd = subs.empty() ? "sbmpd" : "sbmpd " + subs.front()->get_name();
    return cmd + ": error: " + sbmpd::Printable(e.what(), 300) + " (" + cmd + " --help)\n";
  });
  auto commands = Commands();
  std::sort(commands.begin(), commands.end(), [](const auto& a, const auto& b) { return a.name < b.name; });
  std::map<CLI::App*, std::pair<std::string, Runner>> runners;
  for (const auto& c : commands) {
    CLI::App* sub = app.add_subcommand(c.name, c.description);
    runners[sub] = {c.name, c.setup(sub)};
  }
  // An unknown first word is a mistyped command, not a stray argument: say so and list them.
  if (argc > 1 && argv[1][0] != '-') {
    const bool known = std::any_of(commands.begin(), commands.end(), [&](const auto& c) { return c.name == argv[1]; });
    if (!known) {
      std::fprintf(stderr, "sbmpd: unknown command %s; the commands are: %s (sbmpd --help)\n",
                   sbmpd::Quoted(argv[1]).c_str(), CommandList(commands).c_str());
      return 2;
    }
  }
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    if (dynamic_cast<const CLI::RequiredError*>(&e) && app.get_subcommands().empty()) {
      std::fprintf(stderr, "sbmpd: give a command: %s (sbmpd --help)\n", CommandList(commands).c_str());
      return 2;
    }
    return app.exit(e);
  }
  for (auto& [sub, entry] : runners) {
    if (!sub->parsed()) continue;
    try {
      const int rc = entry.second();
      sbmpd::EndByPendingInterrupt();  // a Ctrl-C that came after the last check still ends the run by it
      const int out = FinishStdout(entry.first);
      return rc != 0 ? rc : out;
    } catch (const sbmpd::Error& e) {
      std::fprintf(stderr, "sbmpd %s: error: %s\n", entry.first.c_str(), e.what());
      sbmpd::EndByPendingInterrupt();  // stopped by Ctrl-C: end by that signal (exit status 130 in a shell)
      return 1;
    } catch (const std::filesystem::filesystem_error& e) {
      // The environment, not a bug (a folder that cannot be created, a link loop): name the path.
      const std::string path = !e.path1().empty() ? e.path1().string() : "file system";
      std::fprintf(stderr, "sbmpd %s: error: %s\n", entry.first.c_str(),
                   sbmpd::Error(path, e.code().message()).what());
      return 1;
    } catch (const nlohmann::json::type_error& e) {
      if (e.id == 316) {  // a string that is not UTF-8 (a file name, a script) in a JSON output
        std::fprintf(stderr, "sbmpd %s: error: %s\n", entry.first.c_str(),
                     sbmpd::Error("output", "a name or text given to this command is not valid UTF-8 and cannot be "
                                            "written as JSON; rename the file or re-encode the text as UTF-8").what());
        return 1;
      }
      std::fprintf(stderr, "sbmpd %s: internal error: %s\n", entry.first.c_str(), sbmpd::Printable(e.what(), 300).c_str());
      return 3;
    } catch (const std::bad_alloc&) {
      std::fprintf(stderr, "sbmpd %s: error: out of memory (inputs beyond the limits of docs/limits.md?)\n",
                   entry.first.c_str());
      return 1;
    } catch (const std::exception& e) {
      std::fprintf(stderr, "sbmpd %s: internal error: %s\n", entry.first.c_str(), sbmpd::Printable(e.what(), 300).c_str());
      return 3;
    }
  }
  return 1;
}
