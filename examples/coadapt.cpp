// coadapt — the command-line driver.
//
// This program runs the mesh commands (mesh, remesh, quality, convert, the
// parameter listing) itself and hands the commands that solve to
// `coadapt-fem` beside it (exec, same arguments): those load deal.II, Hypre
// and MPI, about 200 shared libraries and an MPI start that cost ≈ 0.9 s,
// which a remesh or a --help should not pay. Exit statuses: docs/cli.md.
#include <unistd.h>

#include <cerrno>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <iostream>

#include "cli.hpp"
#include "coadapt/mesh/resources.hpp"

namespace {

/// Replaces this process by coadapt-fem with the same arguments.
int exec_fem(char** argv) {
  namespace fs = std::filesystem;
  std::error_code ec;
  const fs::path self = fs::read_symlink("/proc/self/exe", ec);
  const fs::path dir = ec ? fs::path(argv[0]).parent_path() : self.parent_path();
  for (const fs::path& candidate :
       {dir / "coadapt-fem", dir / ".." / "libexec" / "coadapt" / "coadapt-fem"}) {
    if (::access(candidate.c_str(), X_OK) != 0) continue;
    ::execv(candidate.c_str(), argv);
    std::fprintf(stderr, "coadapt: internal error: cannot run %s: %s\n", candidate.c_str(),
                 std::strerror(errno));
    return 3;
  }
  std::fprintf(stderr, "coadapt: internal error: coadapt-fem is not installed beside %s\n",
               dir.c_str());
  return 3;
}

}  // namespace

int main(int argc, char** argv) {
  using namespace coadapt;
  cli::CommandLine cl;
  if (const int status = cli::parse(cl, argc, argv); status >= 0) return status;
  if (cl.needs_fem()) return exec_fem(argv);
  tune_allocator();
  if (cl.verbose) std::cerr << cl.effective_options();
  return cli::guarded([&] {
    if (cl.print_parameters) return print_parameters();
    if (*cl.mesh_cmd) return run_mesh(cl.mesh);
    if (*cl.remesh_cmd) return run_remesh(cl.remesh);
    if (*cl.quality_cmd) return run_quality(cl.quality);
    if (*cl.tetmesh_cmd) return run_tetmesh(cl.tetmesh);
    if (*cl.surfmesh_cmd) return run_surfmesh(cl.surfmesh);
    return run_convert(cl.convert);
  });
}
