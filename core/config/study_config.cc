#include "core/config/study_config.h"

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <map>
#include <set>
#include <sstream>

#include <nlohmann/json.hpp>
#include <toml++/toml.h>

#include "core/io/atomic_file.h"
#include "core/io/embedded_files.h"
#include "core/io/error.h"

namespace sbmpd {
namespace {

constexpr const char* kDefaultsPath = "sbmpd.toml";
constexpr const char* kDefaultsSource = "built-in defaults (sbmpd.toml)";

// The shortest decimal that reads back to `v`, without an exponent where up to 17 digits allow.
std::string Number(double v) {
  char b[40];
  std::string exponent_form;
  for (int digits = 1; digits <= 17; ++digits) {
    std::snprintf(b, sizeof b, "%.*g", digits, v);
    if (std::strtod(b, nullptr) != v) continue;
    if (!std::strchr(b, 'e')) return b;
    if (exponent_form.empty()) exponent_form = b;
  }
  if (!exponent_form.empty()) return exponent_form;
  std::snprintf(b, sizeof b, "%.17g", v);
  return b;
}

// A TOML float literal (always with a '.' or exponent, so it reads back as a float).
std::string TomlFloat(double v) {
  std::string s = Number(v);
  if (s.find_first_of(".eE") == std::string::npos) s += ".0";
  return s;
}

std::string TomlString(const std::string& s) {
  std::ostringstream out;
  out << toml::value<std::string>(s);
  return out.str();
}

// The comment after each `key = value` line of the built-in sbmpd.toml, by "section.key": the
// one description of each parameter, used for command-line help and `sbmpd config` output.
const std::map<std::string, std::string>& FieldHelp() {
  static const std::map<std::string, std::string> help = [] {
    std::map<std::string, std::string> out;
    const std::string text(EmbeddedFile(kDefaultsPath).value_or(""));
    std::istringstream in(text);
    std::string line, section;
    while (std::getline(in, line)) {
      if (line.rfind('[', 0) == 0) {
        section = line.substr(1, line.find(']') - 1);
        continue;
      }
      const size_t eq = line.find(" = "), hash = line.find(" # ");
      if (line.empty() || line[0] == '#' || eq == std::string::npos || hash == std::string::npos) continue;
      std::string comment = line.substr(hash + 3);
      while (!comment.empty() && comment.back() == ' ') comment.pop_back();
      out[section + "." + line.substr(0, line.find_first_of(" =", 0))] = comment;
    }
    return out;
  }();
  return help;
}

}  // namespace

std::vector<ConfigField> ConfigFields(StudyConfig& c) {
  auto& t = c.triangulation;
  auto& s = c.similarity;
  auto& m = c.matching;
  auto& e = c.evaluation;
  auto& x = c.export_;
  // A field: its TOML place, its storage and (numbers) its closed range.
  const auto F = [](const char* section, const char* key, ConfigFieldRef ref, double min = 0, double max = 0) {
    ConfigField f;
    f.section = section;
    f.key = key;
    f.ref = ref;
    f.min = min;
    f.max = max;
    return f;
  };
  std::vector<ConfigField> fields = {
      F("triangulation", "min_confidence", &t.min_confidence, 0, 1),
      F("triangulation", "min_views", &t.min_views, 2, 1000),
      F("triangulation", "max_reprojection_px", &t.max_reprojection_px, 0, 1e6),
      F("triangulation", "weight_by_confidence", &t.weight_by_confidence),
      F("triangulation", "view_labelling", &t.view_labelling),
      F("triangulation", "consensus", &t.consensus),
      F("triangulation", "max_gap", &t.max_gap, 0, 1000000),
      F("triangulation", "association_px", &t.association_px, 1e-6, 1e6),
      F("triangulation", "acquisition_radius_m", &t.acquisition_radius_m, 0, 1e6),
      F("triangulation", "model", &t.model),
      F("triangulation", "fps", &t.fps, 1e-3, 1e4),
      F("similarity", "window_m", &s.window_m, 0, 100),
      F("similarity", "align", &s.align),
      F("similarity", "min_common_joints", &s.min_common_joints, 1, 25),
      F("similarity", "joint_weights", &s.joint_weights),
      F("matching", "threshold", &m.threshold, 0, 1),
      F("matching", "max_mean_joint_m", &m.max_mean_joint_m, 0, 10),
      F("matching", "gate_joint_weights", &m.gate_joint_weights),
      F("matching", "loop_min_s", &m.loop_min_s, 0, 1e6),
      F("matching", "loop_max_s", &m.loop_max_s, 0, 1e6),
      F("matching", "blend_margin", &m.blend_margin, 0, 1000000),
      F("matching", "cost_per_frame", &m.cost_per_frame, 0, 1e12),
      F("evaluation", "tgt_window_m", &e.tgt_window_m, 0, 100),
      F("evaluation", "tgt_threshold", &e.tgt_threshold, 0, 1),
      F("evaluation", "strict_m", &e.strict_m, 1e-9, 10),
      F("export", "rig", &x.rig),
      F("export", "cameras", &x.cameras, 0, 100000),
      F("export", "noise", &x.noise),
      F("export", "noise_scale", &x.noise_scale, 0, 1000),
      F("export", "avatar", &x.avatar),
      F("export", "fps", &x.fps, 1e-3, 1e4),
  };
  for (ConfigField& f : fields) {
    const auto it = FieldHelp().find(f.name());
    if (it != FieldHelp().end()) f.help = it->second;
  }
  return fields;
}

void ApplyStudyConfigToml(const std::string& text, const std::string& source, bool require_all, StudyConfig* config) {
  toml::table root;
  try {
    root = toml::parse(text, source);
  } catch (const toml::parse_error& e) {
    throw Error(source, "line " + std::to_string(e.source().begin.line) + ": TOML syntax error: " +
                            std::string(e.description()));
  }
  std::vector<ConfigField> fields = ConfigFields(*config);
  std::set<std::string> sections, names;
  for (const ConfigField& f : fields) {
    sections.insert(f.section);
    names.insert(f.name());
  }
  for (auto&& [section, node] : root) {
    const std::string sec(section.str());
    if (!sections.count(sec)) throw Error(source, "unknown section [" + sec + "]");
    const toml::table* table = node.as_table();
    if (!table) throw Error(source, "'" + sec + "' must be a table ([" + sec + "])");
    for (auto&& [key, value] : *table) {
      if (!names.count(sec + "." + std::string(key.str())))
        throw Error(source, "unknown key '" + std::string(key.str()) + "' in [" + sec + "]");
    }
  }
  for (ConfigField& f : fields) {
    const toml::node* node = root[f.section][f.key].node();
    const std::string where = "[" + f.section + "] " + f.key;
    if (!node) {
      if (require_all) throw Error(source, where + ": missing");
      continue;
    }
    std::visit(
        [&](auto* target) {
          using T = std::remove_pointer_t<decltype(target)>;
          if constexpr (std::is_same_v<T, bool>) {
            const auto v = node->value_exact<bool>();
            if (!v) throw Error(source, where + ": expected true or false");
            *target = *v;
          } else if constexpr (std::is_same_v<T, std::string>) {
            const auto v = node->value_exact<std::string>();
            if (!v) throw Error(source, where + ": expected a string");
            *target = *v;
          } else if constexpr (std::is_same_v<T, int>) {
            const auto v = node->value_exact<int64_t>();
            if (!v) throw Error(source, where + ": expected an integer");
            if (*v < static_cast<int64_t>(f.min) || *v > static_cast<int64_t>(f.max))
              throw Error(source, where + " = " + std::to_string(*v) + " is outside [" + Number(f.min) + ", " +
                                      Number(f.max) + "]");
            *target = static_cast<int>(*v);
          } else {
            const auto v = node->value<double>();  // integers are accepted for floats
            if (!v || !node->is_number()) throw Error(source, where + ": expected a number");
            if (!std::isfinite(*v)) throw Error(source, where + ": not a finite number");
            *target = *v;
          }
        },
        f.ref);
  }
  CheckStudyConfig(*config, source);
}

void CheckStudyConfig(const StudyConfig& config, const std::string& where) {
  StudyConfig copy = config;
  for (const ConfigField& f : ConfigFields(copy)) {
    double v = 0;
    if (const auto* d = std::get_if<double*>(&f.ref)) v = **d;
    else if (const auto* i = std::get_if<int*>(&f.ref)) v = **i;
    else continue;
    if (!(v >= f.min && v <= f.max))  // NaN fails too
      throw Error(where, f.name() + " = " + Number(v) + " is outside [" + Number(f.min) + ", " + Number(f.max) + "]");
  }
}

const StudyConfig& DefaultStudyConfig() {
  static const StudyConfig defaults = [] {
    const auto bytes = EmbeddedFile(kDefaultsPath);
    if (!bytes) throw Error(kDefaultsSource, "not embedded in this build (core/CMakeLists.txt)");
    StudyConfig c;
    ApplyStudyConfigToml(std::string(*bytes), kDefaultsSource, /*require_all=*/true, &c);
    c.source = kDefaultsSource;
    return c;
  }();
  return defaults;
}

StudyConfig LoadStudyConfig(const std::filesystem::path& path) {
  StudyConfig c = DefaultStudyConfig();
  ApplyStudyConfigToml(ReadFile(path), path.string(), /*require_all=*/false, &c);
  c.source = path.string();
  return c;
}

StudyConfig ResolveStudyConfig(const std::filesystem::path& path) {
  return path.empty() ? DefaultStudyConfig() : LoadStudyConfig(path);
}

SimilarityConfig SimilarityFromJson(const nlohmann::json& j, const std::string& origin) {
  const std::string where = origin + ": recorded similarity";
  if (!j.is_object()) throw Error(where, "not a JSON object");
  StudyConfig c = DefaultStudyConfig();
  for (const ConfigField& f : ConfigFields(c)) {
    if (f.section != "similarity") continue;
    if (!j.contains(f.key)) throw Error(where, "lacks " + f.key);
    const nlohmann::json& v = j[f.key];
    std::visit([&](auto* out) {
      using T = std::remove_pointer_t<decltype(out)>;
      const bool ok = std::is_same_v<T, bool> ? v.is_boolean()
                      : std::is_same_v<T, std::string> ? v.is_string()
                      : std::is_same_v<T, int> ? v.is_number_integer()
                                                 : v.is_number();
      if (!ok) throw Error(where, f.key + " = " + v.dump() + " is of the wrong type");
      *out = v.get<T>();
    }, f.ref);
  }
  CheckStudyConfig(c, where);
  return c.similarity;
}

nlohmann::json StudyConfigJson(const StudyConfig& config) {
  StudyConfig copy = config;
  nlohmann::json j = {{"source", config.source}};
  for (const ConfigField& f : ConfigFields(copy))
    std::visit([&](auto* v) { j[f.section][f.key] = *v; }, f.ref);
  return j;
}

std::string StudyConfigToml(const StudyConfig& config) {
  StudyConfig copy = config;
  std::ostringstream out;
  out << "# sbmpd study config (resolved from " << config.source << ")\n";
  std::string section;
  for (const ConfigField& f : ConfigFields(copy)) {
    if (f.section != section) {
      out << (section.empty() ? "" : "\n") << "[" << f.section << "]\n";
      section = f.section;
    }
    out << f.key << " = ";
    std::visit(
        [&](auto* v) {
          using T = std::remove_pointer_t<decltype(v)>;
          if constexpr (std::is_same_v<T, bool>) out << (*v ? "true" : "false");
          else if constexpr (std::is_same_v<T, std::string>) out << TomlString(*v);
          else if constexpr (std::is_same_v<T, int>) out << *v;
          else out << TomlFloat(*v);
        },
        f.ref);
    out << (f.help.empty() ? "" : "  # " + f.help) << "\n";
  }
  return out.str();
}

}  // namespace sbmpd
