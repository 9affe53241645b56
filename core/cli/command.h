// Self-registering subcommands: each cli/<name>.cc defines a static CommandRegistrar that adds
// its options to a CLI11 subcommand and returns the function that runs it. main.cc holds no list.
#pragma once

#include <functional>
#include <string>
#include <vector>

#include <CLI/CLI.hpp>
#include <nlohmann/json.hpp>

#include "core/io/json_file.h"

namespace sbmpd::cli {

using Runner = std::function<int()>;
// Adds the subcommand's options to `sub` and returns what runs it after parsing.
using Setup = std::function<Runner(CLI::App* sub)>;

struct CommandInfo {
  std::string name, description;
  Setup setup;
};

std::vector<CommandInfo>& Commands();

struct CommandRegistrar {
  CommandRegistrar(std::string name, std::string description, Setup setup) {
    Commands().push_back({std::move(name), std::move(description), std::move(setup)});
  }
};

// Writes a JSON document to stdout followed by a newline.
void PrintJson(const std::string& json_text);
// The same for a JSON value, dumped with DumpJson (core/io/json_file.h: names and paths that are
// not valid UTF-8 are written with replacement characters instead of failing).
void PrintJson(const nlohmann::json& json);
// The same for a text `produce` hands its sink piece by piece (core/io/json_file.h: a document
// too large to hold, such as a shoot day's motion graph), written as it comes.
void PrintJson(const std::function<void(const TextSink&)>& produce);

}  // namespace sbmpd::cli
