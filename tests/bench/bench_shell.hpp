#pragma once
// Shared by the benchmarks that run whole processes beside a peer: a timed
// shell command, and the peer's executable from an environment variable or
// the PATH.
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <initializer_list>
#include <string>

namespace coadapt::bench {

/// Wall seconds of `cmd` through the shell; −1 (and a message naming
/// `who`) when it fails.
inline double run_timed(const std::string& cmd, const char* who) {
  const auto t = std::chrono::steady_clock::now();
  const int rc = std::system(cmd.c_str());
  const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t).count();
  if (rc != 0) {
    std::fprintf(stderr, "%s: '%s' failed (status %d)\n", who, cmd.c_str(), rc);
    return -1;
  }
  return s;
}

/// $ENV if set, else the first of `names` on the PATH, else "".
inline std::string find_peer(const char* env, std::initializer_list<const char*> names) {
  if (const char* e = std::getenv(env)) return e;
  for (const char* name : names)
    if (std::system(("command -v " + std::string(name) + " > /dev/null 2>&1").c_str()) == 0)
      return name;
  return "";
}

}  // namespace coadapt::bench
