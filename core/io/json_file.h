// Reading a JSON file with one-line errors ("<path>: not valid JSON: ...").
#pragma once

#include <filesystem>

#include <nlohmann/json.hpp>

namespace sbmpd {

// Reads and parses `path`; throws sbmpd::Error naming the file when it cannot be read or parsed.
nlohmann::json ReadJsonFile(const std::filesystem::path& path);

}  // namespace sbmpd
