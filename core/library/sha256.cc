#include "core/library/sha256.h"

#include <algorithm>
#include <cstdint>
#include <vector>

#include <nettle/sha2.h>

#include "core/io/error.h"
#include "core/io/input_file.h"

namespace sbmpd {
namespace {

// Streaming SHA-256 over Nettle's (Debian's nettle-dev: assembly with the SHA extensions where the
// CPU has them, core/library/sha256_bench.cc).
class Sha256 {
 public:
  Sha256() { sha256_init(&ctx_); }
  void Update(const unsigned char* data, size_t n) { sha256_update(&ctx_, n, data); }
  std::string Hex() {
    uint8_t digest[SHA256_DIGEST_SIZE];
    sha256_digest(&ctx_, SHA256_DIGEST_SIZE, digest);
    static const char kHex[] = "0123456789abcdef";
    std::string out(2 * SHA256_DIGEST_SIZE, '0');
    for (int k = 0; k < SHA256_DIGEST_SIZE; ++k) {
      out[2 * k] = kHex[digest[k] >> 4];
      out[2 * k + 1] = kHex[digest[k] & 15];
    }
    return out;
  }

 private:
  sha256_ctx ctx_;
};

}  // namespace

std::string Sha256Hex(const std::string& bytes) {
  Sha256 h;
  h.Update(reinterpret_cast<const unsigned char*>(bytes.data()), bytes.size());
  return h.Hex();
}

std::string Sha256FileHex(const std::filesystem::path& path, int64_t max_bytes) {
  InputFile in(path);  // a folder or an unopenable path: an error naming it
  const int64_t cap = in.regular() ? max_bytes : std::min(max_bytes, kMaxStreamBytes);
  if (in.regular() && in.size() > cap)
    throw Error(path.string(), ByteSize(in.size()) + " is larger than the " + ByteSize(cap) + " limit (docs/limits.md)");
  Sha256 h;
  std::vector<char> buf(1 << 16);
  int64_t total = 0;
  for (size_t n; (n = in.Read(buf.data(), buf.size())) > 0;) {
    total += static_cast<int64_t>(n);
    if (total > cap) throw Error(path.string(), "larger than the " + ByteSize(cap) + " limit (docs/limits.md)");
    h.Update(reinterpret_cast<const unsigned char*>(buf.data()), n);
  }
  return h.Hex();
}

}  // namespace sbmpd
