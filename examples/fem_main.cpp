// coadapt-fem — the commands of the coadapt driver that solve (demo, solve,
// adapt). `coadapt` execs this program for them with its own arguments; it
// loads deal.II, Hypre and MPI, which the mesh commands never need.
#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <filesystem>
#include <iostream>

#include "cli.hpp"
#include "coadapt/adapt/adaptive_loop.hpp"
#include "coadapt/adapt/convergence_table.hpp"
#include "coadapt/adapt/study.hpp"
#include "coadapt/adapt/svg_plot.hpp"
#include "coadapt/common/error.hpp"
#include "coadapt/mesh/io.hpp"
#include "coadapt/mesh/quality.hpp"
#include "coadapt/mesh/resources.hpp"
#include "coadapt/solver/mpi.hpp"
#include "coadapt/solver/parameters.hpp"
#include "demo_problem.hpp"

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

/// 2 (numerical failure, with a message) when a cycle failed (study_failure), else 0.
int exit_status(const StudyReport& report, const std::string& output) {
  const StudyFailure f = study_failure(report);
  if (f.status != 0 && mpi_rank() == 0)
    std::fprintf(stderr, "coadapt: %s; results were written to %s/\n", f.message.c_str(),
                 output.c_str());
  return f.status;
}

/// Runs a uniform-refinement study and prints its table. Returns the exit status.
int run_study(const ProblemFile& file, const cli::StudyArgs& a, const std::string& command) {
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
int run_adapt(ProblemFile file, const cli::StudyArgs& a, const std::string& command) {
  namespace fs = std::filesystem;
  const bool root = mpi_rank() == 0;
  const bool compare = file.coadaptation.enabled && file.coadaptation.compare;
  if (root && !a.quiet)
    std::fprintf(
        stdout, "coadapt %s: %s, P%d, %s, %d cycles from %g vertices (x%g), %s%s, output in %s/\n",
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
    std::tie(report, reference) =
        run_adaptive_comparison(file, options, error_only, reference_options);
    reference.command = command;
    Comparison c = compare_at_equal_error(report, reference, file.adaptation.norm);
    c.warm_start = file.coadaptation.baseline == "fair" && file.coadaptation.warm_start;
    c.stopping = file.coadaptation.baseline == "fair" && file.coadaptation.stopping_share > 0
                     ? "balanced"
                     : "tolerance";
    report.comparison = c;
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
      write_file_atomically((fs::path(a.output) / "comparison.md").string(),
                            [&](std::ostream& o) { o << cmp; });
      if (file.output.plots) {
        write_plot(work_precision_svg(report, reference),
                   (fs::path(a.output) / "work-precision.svg").string());
      }
      std::cout << "\n" << cmp << std::flush;
    }
  }
  return exit_status(report, a.output);
}

/// The problem file's effective parameters (after --set), for --verbose.
void print_effective_parameters(const ProblemFile& file) {
  if (mpi_rank() != 0) return;
  std::cerr << "# effective problem-file parameters\n";
  for (const auto& [key, value] : file.entries) std::cerr << key << " = " << value << "\n";
}

int run(const cli::CommandLine& cl) {
  if (cl.verbose && mpi_rank() == 0) std::cerr << cl.effective_options();
  const auto read = [&](const cli::StudyArgs& a) {
    ProblemFile f = read_problem_file(a.problem, a.sets);
    if (cl.verbose) print_effective_parameters(f);
    return f;
  };
  if (*cl.solve_cmd) return run_study(read(cl.solve), cl.solve, "solve");
  if (*cl.adapt_cmd) return run_adapt(read(cl.adapt), cl.adapt, "adapt");
  // The demo, explicitly or by default: the co-adaptation loop on the embedded problem.
  ProblemFile demo =
      parse_problem_text(coadapt_demo_problem, "smooth-aniso (embedded)", cl.demo.sets);
  if (cl.verbose) print_effective_parameters(demo);
  return run_adapt(std::move(demo), cl.demo, "demo");
}

}  // namespace

int main(int argc, char** argv) {
  coadapt::tune_allocator();
  coadapt::cli::CommandLine cl;
  if (const int status = coadapt::cli::parse(cl, argc, argv); status >= 0) return status;
  coadapt::MpiSession mpi(argc, argv);
  return coadapt::cli::guarded([&] { return run(cl); });
}
