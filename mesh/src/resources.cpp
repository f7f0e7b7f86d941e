#include "coadapt/mesh/resources.hpp"

#include <sys/resource.h>
#if defined(__GLIBC__)
#include <malloc.h>
#endif
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <fstream>
#include <string>

#include "coadapt/common/error.hpp"

namespace coadapt {

void tune_allocator() {
#if defined(__GLIBC__)
  if (!std::getenv("MALLOC_MMAP_THRESHOLD_")) ::mallopt(M_MMAP_THRESHOLD, 32 << 20);
  if (!std::getenv("MALLOC_TRIM_THRESHOLD_")) ::mallopt(M_TRIM_THRESHOLD, 1 << 30);
  if (!std::getenv("MALLOC_TOP_PAD_")) ::mallopt(M_TOP_PAD, 64 << 20);
#endif
}

void release_free_memory() {
#if defined(__GLIBC__)
  ::malloc_trim(0);
#endif
}

double available_memory_bytes() {
  double bytes = 0;
  std::ifstream meminfo("/proc/meminfo");
  std::string key;
  double value = 0;
  std::string unit;
  while (meminfo >> key >> value >> unit)
    if (key == "MemAvailable:") {
      bytes = value * 1024;
      break;
    }
  if (bytes <= 0) bytes = static_cast<double>(::sysconf(_SC_PHYS_PAGES)) * ::sysconf(_SC_PAGESIZE);
  rlimit limit{};
  if (::getrlimit(RLIMIT_AS, &limit) == 0 && limit.rlim_cur != RLIM_INFINITY)
    bytes = std::min(bytes, static_cast<double>(limit.rlim_cur));
  return bytes;
}

double vertex_budget(double bytes_per_vertex) {
  return available_memory_bytes() / bytes_per_vertex;
}

void check_vertex_budget(double vertices, double bytes_per_vertex, const std::string& what) {
  COADAPT_CHECK(std::isfinite(vertices) && vertices >= 0, what, ": vertex count ", vertices,
                " is not a number");
  const double budget = vertex_budget(bytes_per_vertex);
  if (vertices <= budget) return;
  char need[64], have[64];
  std::snprintf(need, sizeof need, "%.3g", vertices * bytes_per_vertex / (1u << 30));
  std::snprintf(have, sizeof have, "%.3g", available_memory_bytes() / (1u << 30));
  char count[64];
  std::snprintf(count, sizeof count, "%.3g", vertices);
  throw InputError(detail::concat(what, ": about ", count, " vertices would need ", need, " GiB; ",
                                  have, " GiB are available"));
}

}  // namespace coadapt
