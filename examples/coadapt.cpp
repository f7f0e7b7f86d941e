// coadapt — the command-line driver.
//
// Reads a problem file (or the embedded demo), runs the requested study and
// writes the outputs of INTERFACE.md. Exit status: 0 success, 1 bad input,
// 2 numerical failure (results still written), 3 internal error.
#include <CLI/CLI.hpp>
#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <filesystem>
#include <iostream>

#include "coadapt/mesh/resources.hpp"
#include "coadapt/adapt/adaptive_loop.hpp"
#include "coadapt/adapt/convergence_table.hpp"
#include "coadapt/adapt/svg_plot.hpp"
#include "coadapt/adapt/study.hpp"
#include "coadapt/mesh/error.hpp"
#include "coadapt/mesh/io.hpp"
#include "coadapt/mesh/quality.hpp"
#include "coadapt/solver/mpi.hpp"
#include "coadapt/solver/parameters.hpp"
#include "demo_problem.hpp"
#include "metric_commands.hpp"

namespace {

using namespace coadapt;

/// Progress on stderr: one rewritten line with the elapsed time, only when
/// stderr is a terminal and --quiet is not given.
class Progress {
public:
  explicit Progress(bool enabled) : enabled_(enabled && ::isatty(2) && mpi_rank() == 0) {}
  ~Progress() { finish(); }
  void operator()(const std::string& status) {
    if (!enabled_) return;
    const double t = std::chrono::duration<double>(Clock::now() - start_).count();
    std::fprintf(stderr, "\r\033[K[%7.1f s] %s", t, status.c_str());
    std::fflush(stderr);
    shown_ = true;
  }
  void finish() {
    if (shown_) std::fprintf(stderr, "\r\033[K");
    shown_ = false;
  }

private:
  using Clock = std::chrono::steady_clock;
  bool enabled_;
  bool shown_ = false;
  Clock::time_point start_ = Clock::now();
};

struct StudyArgs {
  std::string problem;
  std::vector<std::string> sets;
  std::string output = "out";
  std::string json;
  bool quiet = false;
};

void add_study_options(CLI::App* cmd, StudyArgs& a) {
  cmd->add_option("--set", a.sets, "override a problem-file entry: \"Subsection/key=value\" (repeatable)");
  cmd->add_option("--output", a.output, "output directory")->capture_default_str();
  cmd->add_option("--json", a.json, "also write the report JSON to this file");
  cmd->add_flag("--quiet", a.quiet, "no progress display");
}

/// 2 (numerical failure, with a message) when a cycle's linear solve did not converge, else 0.
int exit_status(const StudyReport& report, const std::string& output) {
  for (const auto& c : report.cycles) {
    if (!c.solver.converged()) {
      if (mpi_rank() == 0)
        std::fprintf(stderr,
                     "coadapt: the linear solver (%s) did not converge in cycle %d: %s after %d "
                     "iterations, relative residual %.3g; results were written to %s/\n",
                     to_string(c.solver.type).c_str(), c.cycle, to_string(c.solver.status).c_str(),
                     c.solver.iterations, c.solver.relative_residual, output.c_str());
      return 2;
    }
  }
  return 0;
}

/// Runs a uniform-refinement study and prints its table. Returns the exit status.
int run_study(const ProblemFile& file, const StudyArgs& a, const std::string& command) {
  const bool root = mpi_rank() == 0;
  if (root && !a.quiet)
    std::fprintf(stdout, "coadapt %s: %s, P%d, %s, %d cycles, output in %s/\n", command.c_str(),
                 file.path.empty() ? "embedded smooth-aniso problem" : file.path.c_str(),
                 file.discretization.degree, to_string(file.solver.type).c_str(),
                 file.adaptation.cycles, a.output.c_str());
  std::fflush(stdout);
  Progress progress(!a.quiet);
  StudyOptions options;
  options.output_dir = a.output;
  options.progress = [&](const std::string& s) { progress(s); };
  StudyReport report = run_uniform_study(file, options);
  report.command = command;
  progress.finish();
  if (root) {
    write_report_files(report, a.output, a.json);
    std::cout << to_markdown(report) << std::flush;
  }
  return exit_status(report, a.output);
}

/// The co-adaptation loop, and (Co-adaptation/compare) the error-only loop
/// beside it for the work–precision plot. Returns the exit status.
int run_adapt(ProblemFile file, const StudyArgs& a, const std::string& command) {
  namespace fs = std::filesystem;
  const bool root = mpi_rank() == 0;
  const bool compare = file.coadaptation.enabled && file.coadaptation.compare;
  if (root && !a.quiet)
    std::fprintf(stdout, "coadapt %s: %s, P%d, %s, %d cycles from %g vertices (x%g), %s%s, output in %s/\n",
                 command.c_str(), file.path.empty() ? "embedded problem" : file.path.c_str(),
                 file.discretization.degree, to_string(file.solver.type).c_str(), file.adaptation.cycles,
                 file.adaptation.initial_complexity, file.adaptation.complexity_growth,
                 file.coadaptation.enabled ? "co-adapted" : "error-only",
                 compare ? " and error-only for comparison" : "", a.output.c_str());
  Progress progress(!a.quiet);
  StudyOptions options;
  options.output_dir = a.output;
  options.progress = [&](const std::string& s) { progress(s); };
  if (compare) {
    // Warm-up, untimed and discarded: cycles 0 and 1 once, so that the
    // libraries' one-time start-up (deal.II's finite-element tables,
    // Hypre's first set-up, first-touch memory: ≈ 30 ms, a tenth of
    // smooth-aniso's cumulative solve time) is not charged to whichever
    // loop runs first.
    ProblemFile warm = file;
    warm.adaptation.cycles = 2;  // cycle 1: the metric and the remesher too
    StudyOptions quiet;
    quiet.write_cycle_files = false;
    progress("warm-up");
    run_adaptive_study(warm, quiet);
    release_free_memory();
  }
  StudyReport report, reference;
  const std::string reference_dir = (fs::path(a.output) / "error-only").string();
  if (compare) {
    // Both loops in one pass, cycle by cycle (run_adaptive_comparison): the
    // time ratios are of cycles measured moments apart.
    ProblemFile error_only = file;
    error_only.coadaptation.enabled = false;
    for (auto& [key, value] : error_only.entries)
      if (key == "Co-adaptation/enabled") value = "false";
    StudyOptions reference_options = options;
    reference_options.output_dir = reference_dir;
    std::tie(report, reference) = run_adaptive_comparison(file, options, error_only, reference_options);
    reference.command = command;
  } else {
    report = run_adaptive_study(file, options);
  }
  report.command = command;
  progress.finish();
  if (root) {
    write_report_files(report, a.output, a.json);
    std::cout << to_markdown(report) << std::flush;
    if (compare) {
      write_report_files(reference, reference_dir);
      const std::string cmp = comparison_markdown(report, reference);
      write_file_atomically((fs::path(a.output) / "comparison.md").string(), [&](std::ostream& o) { o << cmp; });
      if (file.output.plots) {
        write_plot(work_precision_svg(report, reference), (fs::path(a.output) / "work-precision.svg").string());
      }
      std::cout << "\n" << cmp << std::flush;
    }
  }
  return exit_status(report, a.output);
}

int run(int argc, char** argv) {
  CLI::App app{"coadapt: mesh-solver co-adaptation of elliptic PDEs.\n"
               "Without a command, runs the demo (same as `coadapt demo`)."};
  app.set_version_flag("--version", COADAPT_VERSION);
  bool print_parameters = false;
  app.add_flag("--print-parameters", print_parameters,
               "list every problem-file parameter with its default, range and documentation");
  app.require_subcommand(0, 1);

  StudyArgs demo_args, solve_args, adapt_args;
  auto* demo = app.add_subcommand(
      "demo", "run the embedded default: the co-adaptation loop on the smooth-aniso problem (BENCHMARKS.md), "
              "beside the error-only loop");
  add_study_options(demo, demo_args);

  auto* solve = app.add_subcommand("solve",
                                   "convergence study under uniform refinement "
                                   "(cycle k = k uniform refinements; count = Adaptation/cycles)");
  solve->add_option("problem", solve_args.problem, "problem file (.prm or .json)")->required();
  add_study_options(solve, solve_args);
  auto* adapt = app.add_subcommand("adapt", "the co-adaptation loop (with Co-adaptation/compare, also the "
                                            "error-only loop into OUTPUT/error-only and work-precision.svg)");
  adapt->add_option("problem", adapt_args.problem, "problem file (.prm or .json)")->required();
  add_study_options(adapt, adapt_args);

  std::string mesh_problem, mesh_out;
  std::vector<std::string> mesh_sets;
  auto* mesh = app.add_subcommand("mesh", "write the initial domain mesh of a problem file");
  mesh->add_option("problem", mesh_problem, "problem file (.prm or .json)")->required();
  mesh->add_option("--out", mesh_out, "output mesh (.mesh, .msh or .vtu)")->required();
  mesh->add_option("--set", mesh_sets, "override a problem-file entry (repeatable)");

  RemeshArgs remesh_args;
  auto* remesh = app.add_subcommand("remesh", "unit mesh of a metric: local operations, then ACVT optimisation");
  remesh->add_option("--mesh", remesh_args.mesh, "input mesh (.mesh or .msh)")->required();
  remesh->add_option("--out", remesh_args.out, "output mesh (.mesh or .msh); STEM.vtu and STEM.svg go beside it")->required();
  add_metric_options(remesh, remesh_args.metric);
  remesh->add_option("--acvt", remesh_args.acvt, "ACVT iterations (0: none)")->capture_default_str();
  remesh->add_option("--method", remesh_args.method, "ACVT method: lloyd | lbfgs")->capture_default_str();
  remesh->add_option("--vertices", remesh_args.vertices, "scale the metric to this target vertex count");
  remesh->add_option("--hmin", remesh_args.hmin, "smallest edge length (bounds the metric)");
  remesh->add_option("--hmax", remesh_args.hmax, "largest edge length (bounds the metric)");
  remesh->add_option("--max-anisotropy", remesh_args.max_anisotropy, "largest ratio of the sizes (>= 1)");
  remesh->add_option("--gradation", remesh_args.gradation, "size growth per unit metric length (> 1; Alauzet)");
  remesh->add_option("--json", remesh_args.json, "also write the report JSON to this file");
  remesh->add_flag("--quiet", remesh_args.quiet, "no progress display");

  QualityArgs quality_args;
  auto* quality = app.add_subcommand("quality", "measure a mesh against a metric (BENCHMARKS.md measures)");
  quality->add_option("--mesh", quality_args.mesh, "mesh (.mesh or .msh)")->required();
  add_metric_options(quality, quality_args.metric);
  quality->add_option("--json", quality_args.json, "also write the report JSON to this file");

  ConvertArgs convert_args;
  auto* convert = app.add_subcommand("convert", "read a 2D or 3D mesh (.mesh or .msh), validate it, write it "
                                                "(.mesh, .msh or .vtu)");
  convert->add_option("in", convert_args.in, "input mesh (.mesh or .msh)")->required();
  convert->add_option("out", convert_args.out, "output mesh (.mesh, .msh or .vtu)")->required();

  try {
    app.parse(argc, argv);
  } catch (const CLI::CallForHelp& e) {
    return app.exit(e);
  } catch (const CLI::CallForAllHelp& e) {
    return app.exit(e);
  } catch (const CLI::CallForVersion& e) {
    return app.exit(e);
  } catch (const CLI::ParseError& e) {
    if (mpi_rank() == 0) std::fprintf(stderr, "coadapt: %s (see coadapt --help)\n", e.what());
    return 1;
  }

  if (print_parameters) {
    if (mpi_rank() == 0) std::cout << parameter_documentation();
    return 0;
  }
  if (*mesh) {
    const ProblemFile file = read_problem_file(mesh_problem, mesh_sets);
    const Mesh m = initial_mesh(file);
    if (mpi_rank() == 0) {
      write_mesh(m, mesh_out);
      const auto q = euclidean_quality(m);
      std::printf("wrote %s: %d vertices, %d triangles, %d boundary edges, quality min %.3f mean %.3f\n",
                  mesh_out.c_str(), m.n_vertices(), m.n_triangles(), m.n_edges(), q.quality_min,
                  q.quality_mean);
    }
    return 0;
  }
  if (*remesh) return run_remesh(remesh_args);
  if (*quality) return run_quality(quality_args);
  if (*convert) return run_convert(convert_args);
  if (*solve) return run_study(read_problem_file(solve_args.problem, solve_args.sets), solve_args, "solve");
  if (*adapt) return run_adapt(read_problem_file(adapt_args.problem, adapt_args.sets), adapt_args, "adapt");
  // The demo, explicitly or by default: the co-adaptation loop on the embedded problem.
  return run_adapt(parse_problem_text(coadapt_demo_problem, "smooth-aniso (embedded)", demo_args.sets), demo_args,
                   "demo");
}

}  // namespace

int main(int argc, char** argv) {
  coadapt::tune_allocator();
  coadapt::MpiSession mpi(argc, argv);
  try {
    return run(argc, argv);
  } catch (const coadapt::InputError& e) {
    std::fprintf(stderr, "coadapt: %s\n", e.what());
    return 1;
  } catch (const coadapt::NumericalError& e) {
    std::fprintf(stderr, "coadapt: numerical failure: %s\n", e.what());
    return 2;
  } catch (const std::bad_alloc&) {
    std::fprintf(stderr, "coadapt: out of memory (reduce the problem size)\n");
    return 2;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "coadapt: internal error: %s\n", e.what());
    return 3;
  }
}
