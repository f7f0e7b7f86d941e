#pragma once
// Running the coadapt binary from tests: exit status, stdout, stderr.
#include <sys/wait.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

#include "test_util.hpp"

namespace coadapt::test {

namespace fs = std::filesystem;

struct Outcome {
  int status;
  std::string out, err;
};

inline std::string slurp(const fs::path& p) {
  std::ifstream in(p);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

/// Runs `coadapt ARGS` in `dir` (the child gets no MPI environment of ours);
/// with `timeout_s` > 0 it is killed after that long (status 137).
inline Outcome run_coadapt(const fs::path& dir, const std::string& args, int timeout_s = 0) {
  const std::string limit =
      timeout_s > 0 ? "timeout -s KILL " + std::to_string(timeout_s) + " " : "";
  const std::string cmd = "cd '" + dir.string() + "' && env -u OMPI_COMM_WORLD_SIZE -u PMIX_RANK " +
                          limit + "'" + std::string(COADAPT_BINARY) + "' " + args +
                          " > stdout.txt 2> stderr.txt";
  const int raw = std::system(cmd.c_str());
  Outcome r{WIFEXITED(raw) ? WEXITSTATUS(raw) : -1, slurp(dir / "stdout.txt"),
            slurp(dir / "stderr.txt")};
  fs::remove(dir / "stdout.txt");
  fs::remove(dir / "stderr.txt");
  return r;
}

inline std::string problem(const char* name) { return test::problems_dir() + "/" + name + ".prm"; }

inline int count_lines(const std::string& s) {
  int n = 0;
  for (const char c : s) n += c == '\n';
  return n;
}

}  // namespace coadapt::test
