// The adaptation loop on tetrahedra (error-driven, P1): solve, estimate,
// recover the Hessian, build the Lq-optimal metric at the next vertex
// count, remesh with the tetrahedral metric remesher, interpolate the
// solution for the warm start.
#include <chrono>
#include <cmath>
#include <filesystem>

#include "coadapt/adapt/adaptive_loop.hpp"
#include "coadapt/adapt/error_metric.hpp"
#include "coadapt/adapt/recovery3.hpp"
#include "coadapt/adapt/study.hpp"
#include "coadapt/adapt/svg_plot.hpp"
#include "coadapt/common/error.hpp"
#include "coadapt/mesh/io.hpp"
#include "coadapt/mesh/mesh_svg.hpp"
#include "coadapt/mesh/remesh3.hpp"
#include "coadapt/mesh/resources.hpp"
#include "coadapt/mesh/tetmesh.hpp"
#include "coadapt/mesh/volume_domain.hpp"
#include "coadapt/solver/fe_problem3.hpp"
#include "coadapt/solver/mpi.hpp"
#include "cycle_records.hpp"

namespace coadapt {

namespace {

using Clock = std::chrono::steady_clock;
double seconds_since(Clock::time_point t) {
  return std::chrono::duration<double>(Clock::now() - t).count();
}

/// The Lq-optimal shape det(Q)^{−α} Q in 3D: the vertex density of the
/// optimal metric goes like |D|^{3q/(rq+3)}, so α = ((r − p − 1) q + 2) /
/// (2 (r q + 3)): 1/7 for P1 in L² (Loseille–Alauzet's det^{−1/(2p+3)}),
/// 0 for H¹ and L∞ (as in 2D, error_metric.hpp).
double lq_exponent(ErrorNorm norm) {
  if (norm != ErrorNorm::L2) return 0;
  const double p = 1, r = p + 1, q = 2;
  return ((r - p - 1) * q + 2) / (2 * (r * q + 3));
}

/// |H| with its eigenvalues floored at 1e-10 × the largest of the field.
std::vector<Tensor3> error_model3(const std::vector<Tensor3>& hessian) {
  std::vector<EigenDecomposition3> e(hessian.size());
  double largest = 0;
  for (std::size_t v = 0; v < hessian.size(); ++v) {
    e[v] = eigen3(hessian[v]);
    for (const double l : e[v].lambda) largest = std::max(largest, std::abs(l));
  }
  const double floor = std::max(1e-10 * largest, 1e-300);
  std::vector<Tensor3> q(hessian.size());
  for (std::size_t v = 0; v < hessian.size(); ++v) {
    std::array<double, 3> l{};
    for (int i = 0; i < 3; ++i) l[i] = std::max(std::abs(e[v].lambda[i]), floor);
    q[v] = from_eigen3(l, e[v].vectors);
  }
  return q;
}

/// Scales the shape to `n_vertices` (`expected_vertices3`)
/// under the bounds, a few fixed-point steps as in 2D.
void normalise3(const VolumeMesh& mesh, Metric3& m, double n_vertices, double h_min, double h_max,
                double max_anisotropy) {
  const Metric3 shape = m;
  double alpha = 1;
  for (int it = 0; it < 6; ++it) {
    for (std::size_t v = 0; v < m.tensors.size(); ++v)
      m.tensors[v] = bound(alpha * shape.tensors[v], h_min, h_max, max_anisotropy);
    const double n = expected_vertices3(complexity(mesh, m));
    if (std::abs(n / n_vertices - 1) < 0.01) break;
    alpha *= std::pow(n_vertices / n, 2.0 / 3.0);
  }
}

}  // namespace

StudyReport run_adaptive_study_3d(const ProblemFile& file, const StudyOptions& options) {
  namespace fs = std::filesystem;
  const std::string name = file.path.empty() ? std::string("problem") : file.path;
  COADAPT_CHECK(file.discretization.degree == 1, name,
                ": Discretization/degree = 2: the 3D adaptation loop is P1 for now "
                "(`coadapt solve` runs P2 on tetrahedra)");
  const bool writer = mpi_rank() == 0;
  const Problem problem(file.problem);
  const ErrorNorm norm = parse_error_norm(file.adaptation.norm);
  const auto& a = file.adaptation;
  const int n = a.cycles;
  const double last = a.initial_complexity * std::pow(a.complexity_growth, n - 1);
  check_vertex_budget(last, solve_bytes_per_vertex(1, 3),
                      name +
                          ": Adaptation: the last cycle's target (initial complexity × "
                          "complexity growth^(cycles−1))");
  StudyReport report;
  report.command = "adapt";
  report.dimension = 3;
  report.problem = file.path.empty() ? "(embedded)" : file.path;
  report.parameters = file.entries;
  auto progress = [&](int k, const std::string& phase) {
    if (options.progress) options.progress(detail::concat("cycle ", k + 1, "/", n, ": ", phase));
  };
  auto t = Clock::now();
  progress(0, "initial mesh");
  VolumeMesh mesh = initial_volume_mesh(file);
  problem.check_markers(mesh);
  double mesh_s = seconds_since(t);
  std::optional<MeshQualityRecord> remesh_quality;
  std::vector<double> previous;  // u_h at the previous mesh's vertices
  std::optional<VolumeMesh> previous_mesh;
  const bool warm = file.coadaptation.warm_start;
  double count_ratio = 1;  // delivered / requested vertices, fed forward

  for (int k = 0; k < n; ++k) {
    CycleRecord rec;
    rec.cycle = k;
    rec.n_vertices = mesh.n_vertices();
    rec.n_cells = mesh.n_tetrahedra();
    rec.times.mesh_s = mesh_s;
    rec.decision = "error-only";

    progress(k, detail::concat("assemble (", mesh.n_tetrahedra(), " tetrahedra)"));
    t = Clock::now();
    FeProblem3 fe(mesh, problem, {1});
    fe.assemble();
    rec.times.assemble_s = seconds_since(t);
    rec.n_dofs = fe.n_dofs();

    progress(k, detail::concat("solve (", fe.n_dofs(), " dofs)"));
    t = Clock::now();
    if (warm && previous_mesh) {
      const TetLocator locator(*previous_mesh);
      fe.set_initial_guess([&](const Point3& p) { return locator.interpolate(previous, p); });
    }
    const double warm_s = seconds_since(t);
    rec.solver = fe.solve(file.solver);
    rec.times.solve_s = warm_s + rec.solver.setup_s + rec.solver.solve_s;

    if (problem.has_exact_solution()) {
      progress(k, "errors");
      detail::record_errors(fe, rec);
    }
    progress(k, "estimate");
    const std::vector<double> u = fe.vertex_values();
    Recovered3 rd;
    const std::vector<double> indicator = detail::record_estimate3(mesh, u, rec, &rd);
    detail::record_quality3(mesh, fe, rec);
    if (remesh_quality) rec.mesh_quality.unit_edge_fraction = remesh_quality->unit_edge_fraction;

    if (writer && options.write_cycle_files) {
      progress(k, "write");
      detail::write_cycle_files3(options.output_dir, k, mesh, fe, {{"indicator", indicator}},
                                 file.output);
    }

    // The next mesh: the Lq-optimal metric of the recovered Hessian at the
    // next vertex count, graded, realised by the remesher.
    if (k + 1 < n) {
      progress(k, "metric and remesh");
      t = Clock::now();
      const std::vector<Tensor3> Q = error_model3(rd.hessian);
      Metric3 metric;
      metric.tensors.resize(Q.size());
      const double alpha = lq_exponent(norm);
      for (std::size_t v = 0; v < Q.size(); ++v)
        metric.tensors[v] = std::pow(Q[v].det(), -alpha) * Q[v];
      // The gradation only adds vertices: scale, grade, scale again. What
      // the remesher then delivers against the prediction varies with the
      // problem, so it is fed forward to the next cycle's request.
      const double target = a.initial_complexity * std::pow(a.complexity_growth, k);
      const double request = target / count_ratio;
      normalise3(mesh, metric, request, a.h_min, a.h_max, a.max_anisotropy);
      gradate(mesh, metric, a.gradation);
      normalise3(mesh, metric, request, a.h_min, a.h_max, a.max_anisotropy);
      const BackgroundMetric3 field(mesh, metric, "the cycle's metric");
      Remesh3Report rr;
      VolumeMesh next = remesh3(
          mesh, [&](const Point3& p) { return field(p); }, {}, &rr);
      MeshQualityRecord mq;
      mq.unit_edge_fraction = rr.quality.unit_edge_fraction;
      remesh_quality = mq;
      count_ratio *= next.n_vertices() / target;
      previous = u;
      previous_mesh = std::move(mesh);
      mesh = std::move(next);
      mesh_s = seconds_since(t);
    }
    rec.times.total_s =
        rec.times.mesh_s + rec.times.assemble_s + rec.times.solve_s + rec.times.estimate_s;
    report.cycles.push_back(std::move(rec));
  }
  if (writer && options.write_cycle_files && file.output.plots)
    write_plot(convergence_svg(report, 1),
               (fs::path(options.output_dir) / "convergence.svg").string());
  return report;
}

}  // namespace coadapt
