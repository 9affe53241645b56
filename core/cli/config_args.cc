#include "core/cli/config_args.h"

#include <cmath>
#include <cstdio>

#include "core/cli/validators.h"
#include "core/io/error.h"

namespace sbmpd::cli {
namespace {

// The field `name` of `config` (throws std::logic_error for a name that is not a field: a bug).
ConfigField FindField(StudyConfig& config, const std::string& name) {
  for (const ConfigField& f : ConfigFields(config))
    if (f.name() == name) return f;
  throw std::logic_error("no config field " + name);
}

std::string DefaultText(const ConfigField& f) {
  return std::visit(
      [](auto* v) -> std::string {
        using T = std::remove_pointer_t<decltype(v)>;
        if constexpr (std::is_same_v<T, bool>) return *v ? "true" : "false";
        else if constexpr (std::is_same_v<T, std::string>) return *v;
        else return detail::Short(static_cast<double>(*v));
      },
      f.ref);
}

}  // namespace

ConfigArgs::ConfigArgs(CLI::App* sub) : sub_(sub) {
  sub->add_option("--config", *config_path_,
                  "Study config TOML laid over the defaults (sbmpd.toml; `sbmpd config` prints the resolved one); "
                  "flags override it");
}

CLI::Option* ConfigArgs::Bind(const std::string& flags, const std::string& field, const std::string& help) {
  StudyConfig defaults = ResolveStudyConfig({});
  const ConfigField f = FindField(defaults, field);
  std::string text = (help.empty() ? f.help : help) + " [" + field + ", default " + DefaultText(f) + "]";
  Override o;
  o.field = field;
  std::visit(
      [&](auto* default_value) {
        using T = std::remove_pointer_t<decltype(default_value)>;
        auto value = std::make_shared<T>(*default_value);
        o.option = sub_->add_option(flags, *value, text);
        if constexpr (std::is_same_v<T, int> || std::is_same_v<T, double>) {
          o.option->type_name(std::is_same_v<T, int> ? "INT" : "NUMBER");
        }
        o.apply = [value](const ConfigField& target, const std::string& flag) {
          T* out = std::get<T*>(target.ref);
          if constexpr (std::is_same_v<T, int> || std::is_same_v<T, double>) {
            const double v = static_cast<double>(*value);
            if (!(v >= target.min && v <= target.max))
              throw Error(flag, detail::Short(v) + " is outside [" + detail::Short(target.min) + ", " +
                                    detail::Short(target.max) + "]");
          }
          *out = *value;
        };
      },
      f.ref);
  overrides_.push_back(std::move(o));
  return overrides_.back().option;
}

CLI::Option* ConfigArgs::BindFlag(const std::string& flag, const std::string& field, bool value,
                                  const std::string& help) {
  StudyConfig defaults = ResolveStudyConfig({});
  const ConfigField f = FindField(defaults, field);
  if (!std::holds_alternative<bool*>(f.ref)) throw std::logic_error(field + " is not a boolean");
  Override o;
  o.field = field;
  const std::string text = help + " [sets " + field + " = " + (value ? "true" : "false") + "]";
  o.option = sub_->add_flag(flag, text);
  o.apply = [value](const ConfigField& target, const std::string&) { *std::get<bool*>(target.ref) = value; };
  overrides_.push_back(std::move(o));
  return overrides_.back().option;
}

StudyConfig ConfigArgs::Resolve() const {
  StudyConfig config = ResolveStudyConfig(*config_path_);
  bool overridden = false;
  for (const Override& o : overrides_) {
    if (o.option->count() == 0) continue;
    o.apply(FindField(config, o.field), o.option->get_name());
    overridden = true;
  }
  if (overridden) config.source += " + command-line flags";
  return config;
}

}  // namespace sbmpd::cli
