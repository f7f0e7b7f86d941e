#pragma once
// The coadapt command line, declared once: the `coadapt` program (the mesh
// commands, in-process) and `coadapt-fem` (the commands that solve, which
// load deal.II, Hypre and MPI) parse the same definition.
#include <CLI/CLI.hpp>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "mesh_commands.hpp"
#include "surf_commands.hpp"
#include "tet_commands.hpp"

namespace coadapt::cli {

/// Options of the study commands (demo, solve, adapt).
struct StudyArgs {
  std::string problem;
  std::vector<std::string> sets;
  std::string output = "out";
  std::string json;
  bool quiet = false;
};

/// Every command's options, filled by `parse`.
struct CommandLine {
  CLI::App app{
      "coadapt: mesh-solver co-adaptation of elliptic PDEs.\n"
      "Without a command, runs the demo (same as `coadapt demo`)."};
  bool print_parameters = false;
  bool verbose = false;
  StudyArgs demo, solve, adapt;
  MeshArgs mesh;
  RemeshArgs remesh;
  QualityArgs quality;
  ConvertArgs convert;
  TetMeshArgs tetmesh;
  SurfMeshArgs surfmesh;
  CLI::App *demo_cmd, *solve_cmd, *adapt_cmd, *mesh_cmd, *remesh_cmd, *quality_cmd, *convert_cmd,
      *tetmesh_cmd, *surfmesh_cmd;

  CommandLine();
  CommandLine(const CommandLine&) = delete;
  CommandLine& operator=(const CommandLine&) = delete;

  /// True for the commands `coadapt-fem` runs, the ones that solve (demo,
  /// solve, adapt; no command is the demo).
  bool needs_fem() const;
  /// The effective options of the chosen command, one `--name = value` a line.
  std::string effective_options() const;
};

/// Parses argv into `cl`. Returns an exit status when the program should
/// stop now (help, version, a parse error: message printed), else -1.
int parse(CommandLine& cl, int argc, char** argv);

/// Runs `body`, mapping coadapt's exceptions onto the exit statuses of
/// docs/cli.md (1 bad input, 2 numerical failure, 3 internal error) with a
/// one-line message on stderr.
int guarded(const std::function<int()>& body);

}  // namespace coadapt::cli
