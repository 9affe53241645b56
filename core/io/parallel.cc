#include "core/io/parallel.h"

#include <cstdlib>
#include <thread>

namespace sbmpd {

int DefaultThreadCount() {
  if (const char* env = std::getenv("SBMPD_THREADS")) {
    const int n = std::atoi(env);
    if (n >= 1) return n;
  }
  const unsigned hw = std::thread::hardware_concurrency();
  return hw == 0 ? 1 : static_cast<int>(hw);
}

}  // namespace sbmpd
