// The study config on the command line (core/config/study_config.h): `--config FILE` on every
// command, and flags bound to config fields, so a flag's default, range and help come from the
// one place the parameter is defined (sbmpd.toml). After parsing, Resolve() gives the defaults
// (or the --config file laid over them) with the flags given laid over that.
#pragma once

#include <functional>
#include <memory>
#include <string>
#include <vector>

#include <CLI/CLI.hpp>

#include "core/config/study_config.h"

namespace sbmpd::cli {

class ConfigArgs {
 public:
  // Adds --config to `sub`.
  explicit ConfigArgs(CLI::App* sub);

  // Adds option `flags` (CLI11 spelling, e.g. "-m,--window") overriding config field `field`
  // ("similarity.window_m"). Its help is the field's, followed by the field name and default.
  // `help` replaces the field's description when given.
  CLI::Option* Bind(const std::string& flags, const std::string& field, const std::string& help = "");

  // Adds a flag that sets boolean `field` to `value` when given (e.g. --no-align -> align = false).
  CLI::Option* BindFlag(const std::string& flag, const std::string& field, bool value, const std::string& help);

  // The resolved config. Throws sbmpd::Error naming the flag for a value outside the field's
  // range (NaN included), or naming the --config file for a bad file.
  StudyConfig Resolve() const;

 private:
  struct Override {
    CLI::Option* option = nullptr;
    std::string field;
    std::function<void(const ConfigField&, const std::string& flag)> apply;
  };
  CLI::App* sub_;
  std::shared_ptr<std::string> config_path_ = std::make_shared<std::string>();
  std::vector<Override> overrides_;
};

}  // namespace sbmpd::cli
