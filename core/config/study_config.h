// The study config: every method parameter of sbmpd in one value (docs/method.md).
//
// The defaults live in exactly one place, the repository's sbmpd.toml, which the library compiles
// in (core/io/embedded_files.h) and the Python harness reads with tomllib. DefaultStudyConfig()
// parses that copy and requires every key; a user's file (`--config FILE`) is laid over the
// defaults and may hold only the keys it changes. Unknown sections or keys, wrong types and
// non-finite numbers are errors naming the file and the key, so a typo never silently falls back
// to a default. Every command records the resolved config in its JSON output.
#pragma once

#include <filesystem>
#include <functional>
#include <string>
#include <variant>
#include <vector>

#include <nlohmann/json_fwd.hpp>

namespace sbmpd {

struct TriangulationConfig {  // method.md section 3
  double min_confidence;
  int min_views;
  double max_reprojection_px;
  bool weight_by_confidence;
  bool view_labelling;
  bool consensus;
  int max_gap;
  double association_px;
  double acquisition_radius_m;
  std::string model;
  double fps;
};

struct SimilarityConfig {  // method.md sections 4-5
  int window_m;
  bool align;
  int min_common_joints;
  std::string joint_weights;
};

struct MatchingConfig {  // method.md section 7
  double threshold;
  double max_mean_joint_m;
  std::string gate_joint_weights;
  double loop_min_s;
  double loop_max_s;
  int blend_margin;
  double cost_per_frame;
};

struct EvaluationConfig {  // method.md sections 6 and 6b
  int tgt_window_m;
  double tgt_threshold;
  double strict_m;
};

struct ExportConfig {  // method.md sections 1-2 (read by the Blender export and the harness)
  std::string rig;
  int cameras;
  std::string noise;
  double noise_scale;
  std::string avatar;
  double fps;
};

struct StudyConfig {
  TriangulationConfig triangulation;
  SimilarityConfig similarity;
  MatchingConfig matching;
  EvaluationConfig evaluation;
  ExportConfig export_;  // the TOML section [export]
  // Where the values came from: "built-in defaults (sbmpd.toml)", or the file laid over them.
  std::string source;
};

// A reference to one field of a StudyConfig, for code that walks every parameter (parsing,
// printing, command-line flags).
using ConfigFieldRef = std::variant<double*, int*, bool*, std::string*>;

struct ConfigField {
  std::string section, key;  // TOML table and key, e.g. "similarity", "window_m"
  ConfigFieldRef ref;
  double min = 0, max = 0;   // the accepted range of a number (closed), checked everywhere
  std::string help;          // one line, used by every command-line flag bound to the field
  std::string name() const { return section + "." + key; }
};

// Every field of `config`, in sbmpd.toml's order.
std::vector<ConfigField> ConfigFields(StudyConfig& config);

// The built-in defaults: sbmpd.toml as compiled into the library (parsed once).
const StudyConfig& DefaultStudyConfig();

// The defaults with `path` laid over them. Throws sbmpd::Error("<path>: <problem>") for a file
// that cannot be read, a TOML syntax error (with its line), an unknown section or key, a value of
// the wrong type or a non-finite number, or a value outside the field's range (CheckStudyConfig).
StudyConfig LoadStudyConfig(const std::filesystem::path& path);

// The config a command runs with before its flags: LoadStudyConfig(path), or the defaults when
// `path` is empty.
StudyConfig ResolveStudyConfig(const std::filesystem::path& path);

// A similarity section recorded as JSON (StudyConfigJson's "similarity", e.g. in a take
// library): every key present, each value of its type and in its range. Throws
// sbmpd::Error("<origin>: recorded similarity: <problem>") otherwise.
SimilarityConfig SimilarityFromJson(const nlohmann::json& j, const std::string& origin);

// Lays the keys of a TOML document over `config` (the parsing behind LoadStudyConfig);
// `require_all` makes a missing key an error (the defaults file must be complete).
void ApplyStudyConfigToml(const std::string& toml_text, const std::string& source, bool require_all,
                          StudyConfig* config);

// Range checks of every number against its ConfigField range; throws
// sbmpd::Error("<where>: <section.key> = <value> is outside [min, max]") for the first one out.
void CheckStudyConfig(const StudyConfig& config, const std::string& where);

// The resolved config as JSON ({"source": ..., "triangulation": {...}, ...}), for outputs.
nlohmann::json StudyConfigJson(const StudyConfig& config);

// The resolved config as a complete TOML document (a file LoadStudyConfig reads back to the
// same values), for `sbmpd config`.
std::string StudyConfigToml(const StudyConfig& config);

}  // namespace sbmpd
