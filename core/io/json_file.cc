#include "core/io/json_file.h"

#include "core/io/atomic_file.h"
#include "core/io/error.h"

namespace sbmpd {

nlohmann::json ReadJsonFile(const std::filesystem::path& path) {
  const std::string text = ReadFile(path);
  try {
    return nlohmann::json::parse(text);
  } catch (const nlohmann::json::exception& e) {
    throw Error(path.string(), std::string("not valid JSON: ") + e.what());
  }
}

}  // namespace sbmpd
