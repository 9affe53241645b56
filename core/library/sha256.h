// SHA-256 (FIPS 180-4) of files and byte strings, for the take library's checksums of skeleton
// CSVs (docs/library.md). Plain C++; no crypto library needed for a checksum.
#pragma once

#include <cstdint>
#include <filesystem>
#include <string>

namespace sbmpd {

// The SHA-256 of `bytes` as 64 lower-case hex digits.
std::string Sha256Hex(const std::string& bytes);

// The SHA-256 of a file's contents; throws sbmpd::Error("<path>: cannot read ...") on failure.
std::string Sha256FileHex(const std::filesystem::path& path);

}  // namespace sbmpd
