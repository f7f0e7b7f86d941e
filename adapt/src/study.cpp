#include "coadapt/adapt/study.hpp"

#include <chrono>
#include <cmath>
#include <filesystem>

#include "coadapt/adapt/recovery3.hpp"
#include "coadapt/adapt/svg_plot.hpp"
#include "coadapt/common/error.hpp"
#include "coadapt/mesh/domain.hpp"
#include "coadapt/mesh/io.hpp"
#include "coadapt/mesh/mesh_svg.hpp"
#include "coadapt/mesh/quality.hpp"
#include "coadapt/mesh/resources.hpp"
#include "coadapt/mesh/tetmesh.hpp"
#include "coadapt/mesh/volume_domain.hpp"
#include "coadapt/solver/fe_problem.hpp"
#include "coadapt/solver/fe_problem3.hpp"
#include "coadapt/solver/mpi.hpp"
#include "cycle_records.hpp"

namespace coadapt {

namespace {
using Clock = std::chrono::steady_clock;
double seconds_since(Clock::time_point t) {
  return std::chrono::duration<double>(Clock::now() - t).count();
}
}  // namespace

namespace {

/// The 3D study: the same cycle records on tetrahedra, 1→8 refinement.
StudyReport run_uniform_study_3d(const ProblemFile& file, const StudyOptions& options) {
  namespace fs = std::filesystem;
  const bool writer = mpi_rank() == 0;
  const Problem problem(file.problem);
  StudyReport report;
  report.command = "solve";
  report.dimension = 3;
  report.problem = file.path.empty() ? "(embedded)" : file.path;
  report.parameters = file.entries;
  const int n = file.adaptation.cycles;
  auto progress = [&](int k, const std::string& phase) {
    if (options.progress) options.progress(detail::concat("cycle ", k + 1, "/", n, ": ", phase));
  };
  auto t = Clock::now();
  progress(0, "initial mesh");
  VolumeMesh mesh = initial_volume_mesh(file);
  double mesh_s = seconds_since(t);
  problem.check_markers(mesh);
  const auto sphere = boundary_sphere(file.problem.domain);
  check_vertex_budget(mesh.n_vertices() * std::pow(8.0, n - 1),
                      solve_bytes_per_vertex(file.discretization.degree, 3),
                      detail::concat("Adaptation/cycles: ", n - 1, " uniform refinements of the ",
                                     mesh.n_vertices(), "-vertex initial mesh"));
  for (int k = 0; k < n; ++k) {
    if (k > 0) {
      progress(k, "refine");
      t = Clock::now();
      mesh = refine_uniform(mesh, sphere);
      mesh_s = seconds_since(t);
    }
    CycleRecord rec;
    rec.cycle = k;
    rec.n_vertices = mesh.n_vertices();
    rec.n_cells = mesh.n_tetrahedra();
    rec.times.mesh_s = mesh_s;

    progress(k, detail::concat("assemble (", mesh.n_tetrahedra(), " tetrahedra)"));
    t = Clock::now();
    FeProblem3 fe(mesh, problem, {file.discretization.degree});
    fe.assemble();
    rec.times.assemble_s = seconds_since(t);
    rec.n_dofs = fe.n_dofs();

    progress(k, detail::concat("solve (", fe.n_dofs(), " dofs)"));
    rec.solver = fe.solve(file.solver);
    rec.times.solve_s = rec.solver.setup_s + rec.solver.solve_s;
    rec.times.total_s = rec.times.mesh_s + rec.times.assemble_s + rec.times.solve_s;

    std::vector<double> cell_error;
    if (problem.has_exact_solution()) {
      progress(k, "errors");
      cell_error = detail::record_errors(fe, rec);
    }
    // The ZZ and residual estimates (P1).
    std::vector<double> indicator;
    if (file.discretization.degree == 1) {
      progress(k, "estimate");
      const std::vector<double> u = fe.vertex_values();
      indicator = detail::record_estimate3(mesh, u, rec);
      detail::record_residual3(mesh, u, problem, file.adaptation.estimator, *rec.estimate, rec);
    }
    detail::record_quality3(mesh, rec);
    rec.diagnostics.positive_offdiagonal = fe.matrix().count_positive_offdiagonal();

    if (writer && options.write_cycle_files) {
      progress(k, "write");
      std::map<std::string, std::vector<double>> fields;
      if (!cell_error.empty()) fields["error_H1"] = cell_error;
      if (!indicator.empty()) fields["indicator"] = indicator;
      detail::write_cycle_files3(options.output_dir, k, mesh, fe, std::move(fields), file.output);
    }
    report.cycles.push_back(std::move(rec));
  }
  if (writer && options.write_cycle_files && file.output.plots) {
    const std::string svg = convergence_svg(report, file.discretization.degree);
    write_plot(svg, (fs::path(options.output_dir) / "convergence.svg").string());
  }
  return report;
}

}  // namespace

StudyReport run_uniform_study(const ProblemFile& file, const StudyOptions& options) {
  if (file.problem.dimension == 3) return run_uniform_study_3d(file, options);
  namespace fs = std::filesystem;
  const bool writer = mpi_rank() == 0;
  const Problem problem(file.problem);
  StudyReport report;
  report.command = "solve";
  report.problem = file.path.empty() ? "(embedded)" : file.path;
  report.parameters = file.entries;

  const int n = file.adaptation.cycles;
  auto progress = [&](int k, const std::string& phase) {
    if (options.progress) options.progress(detail::concat("cycle ", k + 1, "/", n, ": ", phase));
  };
  auto t = Clock::now();
  progress(0, "initial mesh");
  Mesh mesh = initial_mesh(file);
  double mesh_s = seconds_since(t);
  problem.check_markers(mesh);
  // Each refinement multiplies the vertex count by about 4: refuse up front
  // what the last cycle could not hold.
  check_vertex_budget(mesh.n_vertices() * std::pow(4.0, n - 1),
                      solve_bytes_per_vertex(file.discretization.degree),
                      detail::concat("Adaptation/cycles: ", n - 1, " uniform refinements of the ",
                                     mesh.n_vertices(), "-vertex initial mesh"));

  for (int k = 0; k < n; ++k) {
    if (k > 0) {
      progress(k, "refine");
      t = Clock::now();
      mesh = refine_uniform(mesh);
      mesh_s = seconds_since(t);
    }
    CycleRecord rec;
    rec.cycle = k;
    rec.n_vertices = mesh.n_vertices();
    rec.n_cells = mesh.n_triangles();
    rec.times.mesh_s = mesh_s;

    progress(k, detail::concat("assemble (", mesh.n_triangles(), " triangles)"));
    t = Clock::now();
    FeProblem fe(mesh, problem, fe_options_for(file.discretization.degree, file.solver));
    fe.assemble();
    rec.times.assemble_s = seconds_since(t);
    rec.n_dofs = fe.n_dofs();

    progress(k, detail::concat("solve (", fe.n_dofs(), " dofs)"));
    rec.solver = fe.solve(file.solver);
    rec.times.solve_s = rec.solver.setup_s + rec.solver.solve_s;
    rec.times.total_s = rec.times.mesh_s + rec.times.assemble_s + rec.times.solve_s;

    std::vector<double> cell_error;
    if (problem.has_exact_solution()) {
      progress(k, "errors");
      cell_error = detail::record_errors(fe, rec);
    }
    const QualityStats q = euclidean_quality(mesh);
    rec.mesh_quality.quality_min = q.quality_min;
    rec.mesh_quality.quality_mean = q.quality_mean;
    rec.mesh_quality.anisotropy_max = q.anisotropy_max;
    rec.mesh_quality.max_angle_deg = q.max_angle_deg;
    rec.diagnostics.positive_offdiagonal = count_positive_offdiagonal(fe.matrix_rows()).entries;

    // A distributed system's VTU is written by every rank (its own cells).
    const bool every_rank = file.output.vtu && fe.is_distributed();
    if (options.write_cycle_files && (writer || every_rank)) {
      progress(k, "write");
      const fs::path dir(options.output_dir);
      const std::string stem = "cycle-" + std::to_string(k);
      if (writer) {
        write_medit_mesh(mesh, (dir / (stem + ".mesh")).string());
        write_medit_sol({1, fe.vertex_values()}, (dir / (stem + ".sol")).string());
      }
      const auto quality = triangle_qualities(mesh);
      if (file.output.vtu) {
        std::map<std::string, std::vector<double>> fields{{"quality", quality}};
        if (!cell_error.empty()) fields["error_H1"] = cell_error;
        fe.write_vtu((dir / (stem + ".vtu")).string(), fields);
      }
      if (writer && file.output.plots) {
        const std::string svg = mesh_svg(mesh, quality);
        write_file_atomically((dir / ("mesh-" + std::to_string(k) + ".svg")).string(),
                              [&](std::ostream& o) { o << svg; });
      }
    }
    report.cycles.push_back(std::move(rec));
  }
  if (writer && options.write_cycle_files && file.output.plots) {
    const std::string svg = convergence_svg(report, file.discretization.degree);
    write_plot(svg, (fs::path(options.output_dir) / "convergence.svg").string());
  }
  return report;
}

}  // namespace coadapt
