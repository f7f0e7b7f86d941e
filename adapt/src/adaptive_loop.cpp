#include "coadapt/adapt/adaptive_loop.hpp"

#include "coadapt/mesh/resources.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <limits>
#include <sstream>

#include "coadapt/adapt/coadaptation.hpp"
#include "coadapt/adapt/error_metric.hpp"
#include "coadapt/adapt/estimators.hpp"
#include "coadapt/adapt/svg_plot.hpp"
#include "coadapt/common/error.hpp"
#include "coadapt/mesh/io.hpp"
#include "coadapt/mesh/quality.hpp"
#include "coadapt/mesh/remesh.hpp"
#include "coadapt/solver/fe_problem.hpp"
#include "coadapt/solver/mpi.hpp"

namespace coadapt {

namespace {

using Clock = std::chrono::steady_clock;
double seconds_since(Clock::time_point t) { return std::chrono::duration<double>(Clock::now() - t).count(); }

// Largest eigenvalue ratio of K at the vertices of a mesh.
double diffusion_anisotropy(const Problem& problem, const Mesh& mesh) {
  double a = 1;
  for (const auto& p : mesh.points) {
    const auto K = problem.diffusion(p);
    const auto e = eigen(Tensor2{K[0], K[1], K[2]});
    if (e.lambda2 > 0) a = std::max(a, e.lambda1 / e.lambda2);
  }
  return a;
}

// Balanced stopping: c with ‖e‖ ≤ ‖e‖_A / c in the adaptation norm, for
// every e of the FE space that vanishes where u is prescribed (0: no such
// bound). ‖e‖_A² ≥ k_min |e|²_H1 (k_min the smallest eigenvalue of K at the
// vertices; a reaction term only adds); with Dirichlet conditions on the
// whole boundary, |e|²_H1 ≥ λ₁ ‖e‖²_L2 with λ₁ ≥ π²(1/W² + 1/H²), the first
// Dirichlet eigenvalue of the bounding box W × H (domain monotonicity).
double stopping_factor(const Problem& problem, const Mesh& mesh, ErrorNorm norm) {
  if (norm == ErrorNorm::Linf) return 0;
  double k_min = std::numeric_limits<double>::infinity();
  double x0 = k_min, x1 = -k_min, y0 = k_min, y1 = -k_min;
  for (const auto& p : mesh.points) {
    const auto K = problem.diffusion(p);
    k_min = std::min(k_min, eigen(Tensor2{K[0], K[1], K[2]}).lambda2);
    x0 = std::min(x0, p[0]), x1 = std::max(x1, p[0]), y0 = std::min(y0, p[1]), y1 = std::max(y1, p[1]);
  }
  if (!(k_min > 0)) return 0;
  if (norm == ErrorNorm::H1) return std::sqrt(k_min);
  const auto& spec = problem.spec();
  const bool dirichlet_everywhere =
      spec.dirichlet_markers == "all" && spec.neumann_markers.find_first_not_of(" \t") == std::string::npos;
  if (!dirichlet_everywhere || !(x1 > x0) || !(y1 > y0)) return 0;
  const double pi2 = M_PI * M_PI;
  return std::sqrt(k_min * pi2 * (1 / ((x1 - x0) * (x1 - x0)) + 1 / ((y1 - y0) * (y1 - y0))));
}

// "lo, hi" of Problem/solution bounds, or none.
std::optional<std::array<double, 2>> parse_bounds(const std::string& text) {
  if (text.find_first_not_of(" \t") == std::string::npos) return std::nullopt;
  std::string s = text;
  std::replace(s.begin(), s.end(), ',', ' ');
  std::istringstream in(s);
  double lo, hi;
  std::string rest;
  if (!(in >> lo >> hi) || (in >> rest) || !(lo <= hi))
    throw InputError(detail::concat("Problem/solution bounds = '", text, "': expected 'lo, hi' with lo <= hi"));
  return std::array<double, 2>{lo, hi};
}

// Values outside [lo, hi] beyond round-off (1e-9 of the range, at least 1e-9).
int count_bound_violations(const std::vector<double>& values, const std::array<double, 2>& bounds) {
  const double tol = 1e-9 * std::max(1.0, std::abs(bounds[1] - bounds[0]));
  return static_cast<int>(std::count_if(values.begin(), values.end(), [&](double v) {
    return v < bounds[0] - tol || v > bounds[1] + tol;
  }));
}

// Rows of A with a positive off-diagonal entry (M-matrix violations).
int rows_with_positive_offdiagonal(const CsrMatrix& A) {
  int n = 0;
  for (int i = 0; i < A.n_rows; ++i) {
    double diag = 0;
    for (int k = A.row_ptr[i]; k < A.row_ptr[i + 1]; ++k)
      if (A.col_idx[k] == i) diag = std::abs(A.values[k]);
    for (int k = A.row_ptr[i]; k < A.row_ptr[i + 1]; ++k)
      if (A.col_idx[k] != i && A.values[k] > 1e-12 * diag) {
        ++n;
        break;
      }
  }
  return n;
}

}  // namespace

// One run of the loop, a cycle at a time (see AdaptiveRun).
struct AdaptiveRun::State {
  State(const ProblemFile& f, const StudyOptions& o)
      : file(f),
        options(o),
        writer(mpi_rank() == 0),
        coadapt(f.coadaptation.enabled),
        problem(f.problem),
        bounds(parse_bounds(f.problem.solution_bounds)),
        norm(parse_error_norm(f.adaptation.norm)),
        hessian(parse_hessian_recovery(f.adaptation.hessian_recovery)),
        gradient(parse_gradient_recovery(f.adaptation.gradient_recovery)),
        degree(f.discretization.degree),
        n(f.adaptation.cycles) {
    const double last = file.adaptation.initial_complexity *
                        std::pow(file.adaptation.complexity_growth, file.adaptation.cycles - 1);
    check_vertex_budget(last, solve_bytes_per_vertex(degree),
                        (file.path.empty() ? std::string("problem") : file.path) +
                            ": Adaptation: the last cycle's target (initial complexity × complexity "
                            "growth^(cycles−1))");
    report.command = "adapt";
    report.problem = file.path.empty() ? "(embedded)" : file.path;
    report.parameters = file.entries;
    const auto t = Clock::now();
    progress(0, "initial mesh");
    mesh = initial_mesh(file);
    mesh_s = seconds_since(t);
    problem.check_markers(mesh);
    policy = std::make_unique<CoadaptationPolicy>(file, diffusion_anisotropy(problem, mesh));
  }

  void progress(int k, const std::string& phase) const {
    if (options.progress)
      options.progress(detail::concat(coadapt ? "" : "error-only ", "cycle ", k + 1, "/", n, ": ", phase));
  }
  void cycle(int k);

  const ProblemFile file;
  const StudyOptions options;
  const bool writer;
  const bool coadapt;
  const Problem problem;
  const std::optional<std::array<double, 2>> bounds;
  const ErrorNorm norm;
  const HessianRecovery hessian;
  const GradientRecovery gradient;
  const int degree;
  const int n;
  int next = 0;  // the next cycle
  StudyReport report;
  Mesh mesh;
  double mesh_s = 0;
  std::unique_ptr<CoadaptationPolicy> policy;
  Mesh previous_mesh;
  // K-Delaunay mode: the remesher's mesh before the K⁻¹ reconnection (same
  // vertices as `mesh`), the next remesh's start: it is a unit mesh of the
  // error metric already, the reconnected one is not.
  std::optional<Mesh> unit_mesh, previous_unit_mesh;
  NodalField previous_u;
  std::vector<double> cell_quality_metric;
  std::optional<MetricMeshQuality> metric_quality;
  std::string remesh_note;
  double remesher_quality_min = 1;  // of the last remeshed mesh (1: the initial mesh)
  Metric previous_metric;
  std::vector<Tensor2> previous_Q;  // error model of the previous solution
  // Vertex-count feedback: the remesher's excess over the count it was
  // asked for (the normalisation counts the boundary already; what remains
  // is the coarse mesh the complexity is integrated on, and corners). The
  // estimate is the mean of the excess expected for a cycle and the one
  // measured there (exponential smoothing: the full last excess doubled
  // the cycle-to-cycle scatter when the policy changed the element shapes
  // in between, ±8–12 % on variable-aniso), scaled by √(N_last/N_next)
  // like a boundary effect; the metric is normalised to the target
  // divided by 1 + estimate.
  double last_asked = 0, excess_estimate = 0;
  // Balanced stopping: the previous cycle's smallest estimate in the
  // adaptation norm and its dof count.
  double last_estimate = 0;
  int last_n_dofs = 0;
};

void AdaptiveRun::State::cycle(int k) {
  namespace fs = std::filesystem;
  CoadaptationPolicy& policy = *this->policy;
  CycleRecord rec;
  rec.cycle = k;
  auto t = Clock::now();
  if (k > 0) {
    // The next mesh from the previous solution.
    const double target = file.adaptation.initial_complexity * std::pow(file.adaptation.complexity_growth, k - 1);
    progress(k, detail::concat("metric (", static_cast<long>(target), " vertices)"));
    Metric M = lp_shape(previous_Q, degree, norm);
    const ShapeTargets& shape = policy.shape();
    const double a_max = coadapt ? std::min(shape.max_anisotropy, file.adaptation.max_anisotropy)
                                 : file.adaptation.max_anisotropy;
    const double expected_excess =
        last_asked > 0 ? std::clamp(excess_estimate * std::sqrt(last_asked / target), -0.3, 0.5) : 0.0;
    const double asked = target / (1 + expected_excess);
    const auto normalise = [&] {
      normalise_to_vertices(previous_mesh, M, asked, file.adaptation.h_min, file.adaptation.h_max, a_max);
    };
    normalise();
    // K-Delaunay mode: the vertices follow the error metric alone, the
    // connectivity comes from K⁻¹ (after the remesh, below).
    if (coadapt && shape.alignment > 0 && !shape.k_delaunay) {
      intersect_diffusion_alignment(previous_mesh, M, problem, shape.alignment, a_max);
      normalise();
    }
    if (file.adaptation.gradation > 1) {
      gradate(previous_mesh, M, file.adaptation.gradation);
      normalise();
    }
    rec.coadaptation["target_vertices"] = target;
    rec.coadaptation["asked_vertices"] = asked;
    progress(k, "remesh");
    const BackgroundMetric background(previous_mesh, M);
    RemeshOptions ro;
    ro.acvt.iterations = coadapt ? shape.acvt_iterations : file.adaptation.acvt_iterations;
    // Exactly the target when the count ends close to it (both loops: the
    // comparison is then at equal vertex counts).
    if (file.adaptation.exact_count_tolerance > 0) {
      ro.exact_vertices = static_cast<int>(std::lround(target));
      ro.exact_tolerance = file.adaptation.exact_count_tolerance;
    }
    // K-Delaunay mode: the remesher's unit mesh of M without its ACVT;
    // the ACVT runs after the flips to K⁻¹-Delaunay, on the connectivity
    // the solver will use (below).
    const bool k_connectivity = coadapt && shape.k_delaunay;
    const int acvt_iterations = ro.acvt.iterations;
    if (k_connectivity) ro.acvt.iterations = 0;
    RemeshReport rr;
    mesh = remesh(previous_unit_mesh ? *previous_unit_mesh : previous_mesh, background, ro, &rr);
    if (k_connectivity) {
      // Delaunay in K⁻¹: the P1 stiffness matrix is an M-matrix (exactly
      // for a constant K), hence the discrete maximum principle.
      const AnalyticMetric k_inverse([&](const Point2& p) {
        const auto K = problem.diffusion(p);
        return inverse(Tensor2{K[0], K[1], K[2]});
      });
      unit_mesh = mesh;
      rec.coadaptation["k_delaunay_flips"] = static_cast<double>(delaunay_reconnect(mesh, k_inverse));
      // Then the ACVT of M's energy with its reconnection Delaunay in K⁻¹:
      // the generators move to where the K⁻¹-Delaunay triangles suit M,
      // which the remesher's ACVT (reconnecting in M) cannot see. Lloyd's
      // sweeps: L-BFGS's curvature pairs come from an energy that the
      // reconnection in another metric changes between steps. Measured on
      // dmp-aniso against two 512k-vertex references (H¹ / energy / L²):
      // - 32k vertices (8 cycles): 0.208/0.217 → 0.189/0.193, 0.358/0.327
      //   → 0.332/0.299, 3.8/4.2e-5 → 3.2/3.5e-5; H¹ 1.06× error-only's
      //   → 0.96× (the mean of the two). L-BFGS here: H¹ 0.197/0.201.
      // - 27k (6 cycles from 700, growth 2.5): H¹ 0.247/0.277 → 0.227/0.257,
      //   0.99× → 0.92× error-only's.
      // The same mesh time (no ACVT in the remesher); AMG iterations 12 →
      // 15. Lloyd 4 / 16 iterations: H¹ 0.193/0.198, 0.190/0.191. Exact
      // K⁻¹-Delaunay flips last (the ACVT's flips test only around the
      // vertices it moved far).
      if (acvt_iterations > 0) {
        AcvtOptions ko = ro.acvt;
        ko.method = AcvtMethod::Lloyd;
        ko.iterations = acvt_iterations;
        ko.connectivity = &k_inverse;
        optimize_acvt(mesh, background, ko);
        rec.coadaptation["k_delaunay_flips_after_acvt"] =
            static_cast<double>(delaunay_reconnect(mesh, k_inverse));
      }
    }
    // The remesher's own count, before the adjustment to the target.
    const double measured_excess = (mesh.n_vertices() - rr.count_adjustment) / asked - 1;
    rec.coadaptation["count_adjustment"] = static_cast<double>(rr.count_adjustment);
    excess_estimate = last_asked > 0 ? 0.5 * (expected_excess + measured_excess) : measured_excess;
    last_asked = asked;
    mesh_s = seconds_since(t);
    remesh_note = rr.status == RemeshStatus::Degraded ? rr.message : "";
    // The policy's minimum metric quality: the remesher's own (in mesh_s).
    remesher_quality_min = rr.quality_min;
    // The mesh against its metric, sampled again: reports and pictures
    // (not counted in either loop).
    const Metric on_mesh = sample(background, mesh);
    metric_quality = measure(mesh, on_mesh);
    cell_quality_metric = metric_qualities(mesh, on_mesh);
    previous_metric = on_mesh;
  }
  rec.n_vertices = mesh.n_vertices();
  rec.n_cells = mesh.n_triangles();
  rec.times.mesh_s = mesh_s;

  progress(k, detail::concat("assemble (", mesh.n_triangles(), " triangles)"));
  t = Clock::now();
  FeProblem fe(mesh, problem, {degree});
  fe.assemble();
  rec.times.assemble_s = seconds_since(t);
  rec.n_dofs = fe.n_dofs();

  LinearSolverOptions so = file.solver;
  if (coadapt) {
    so.amg = policy.amg();
  }
  progress(k, detail::concat("solve (", fe.n_dofs(), " dofs)"));
  // The initial guess is part of the solve's cost (counted in solve_s).
  t = Clock::now();
  if (coadapt && file.coadaptation.warm_start && k > 0) {
    // K-Delaunay mode: located in the unit mesh of the same vertices (the
    // same nodal values, a triangulation shaped by the error metric, not
    // stretched by K⁻¹: shorter walks); a piecewise-linear guess either way.
    const PointLocator locator(previous_unit_mesh ? *previous_unit_mesh : previous_mesh);
    int hint = -1;
    const auto& values = previous_u.vertex_values;
    fe.set_initial_guess([&](const Point2& p) { return locator.interpolate(values, p, hint); });
  }
  // Balanced stopping (the solver listens to the estimator): an algebraic
  // error of `share` × the discretization error the previous cycle's
  // estimate predicts at this size (optimal rate r: η N^{r/2} constant).
  const double share = file.coadaptation.stopping_share;
  const int rate_order = norm == ErrorNorm::H1 ? degree : degree + 1;
  const double c_stop = coadapt && share > 0 && so.type == SolverType::AmgPcg && last_estimate > 0
                            ? stopping_factor(problem, mesh, norm)
                            : 0.0;
  if (c_stop > 0) {
    const double predicted =
        last_estimate * std::pow(static_cast<double>(last_n_dofs) / fe.n_dofs(), 0.5 * rate_order);
    so.energy_tolerance = share * predicted * c_stop;
    rec.coadaptation["stopping_predicted_estimate"] = predicted;
    rec.coadaptation["stopping_energy_tolerance"] = so.energy_tolerance;
  }
  const double guess_s = seconds_since(t);
  rec.solver = fe.solve(so);
  rec.times.solve_s = guess_s + rec.solver.setup_s + rec.solver.solve_s;
  // A balanced stop solved on from where it ended, to `energy_tolerance`
  // (0: to Solver/tolerance); counted in solve_s, its iterations added.
  const auto solve_on = [&](double energy_tolerance, const char* why, const char* key) {
    progress(k, detail::concat("solve on (", why, ")"));
    const auto t_on = Clock::now();
    LinearSolverOptions on = so;
    on.energy_tolerance = energy_tolerance;
    const SolveReport more = fe.solve(on);
    rec.times.solve_s += seconds_since(t_on);
    rec.solver.iterations += more.iterations;
    rec.solver.status = more.status;
    rec.solver.relative_residual = more.relative_residual;
    rec.solver.energy_error_estimate = more.energy_error_estimate;
    rec.solver.stopped_on_energy = more.stopped_on_energy;
    rec.solver.asymptotic_factor = more.asymptotic_factor;
    rec.coadaptation[key] = 1;
  };
  // The discrete maximum principle holds for the discrete solution, not for
  // every iterate: a balanced stop that leaves Problem/solution bounds
  // solves on to Solver/tolerance.
  if (bounds && rec.solver.stopped_on_energy) {
    const auto t_check = Clock::now();
    const bool outside = count_bound_violations(fe.vertex_values(), *bounds) > 0;
    rec.times.solve_s += seconds_since(t_check);  // the stop's own check: the co-adapted loop's work
    if (outside) solve_on(0, "bounds", "stopping_bounds_resolves");
  }

  // Diagnostics on the same matrix (not counted as work).
  const CsrMatrix& A = fe.matrix();
  const auto t_count = Clock::now();
  const int pos_rows = rows_with_positive_offdiagonal(A);
  const double count_s = seconds_since(t_count);
  rec.coadaptation["positive_offdiagonal"] = A.count_positive_offdiagonal();
  rec.coadaptation["positive_offdiagonal_rows"] = pos_rows;
  if (file.coadaptation.cg_diagnostic_iterations > 0 && file.solver.type == SolverType::AmgPcg) {
    progress(k, "CG-Jacobi diagnostic");
    LinearSolverOptions cg;
    cg.type = SolverType::CgJacobi;
    cg.tolerance = file.solver.tolerance;
    cg.max_iterations = file.coadaptation.cg_diagnostic_iterations;
    std::vector<double> x;
    const SolveReport r = solve_linear(A, fe.rhs(), x, cg);
    rec.coadaptation["cg_jacobi_iterations"] = r.iterations;
    rec.coadaptation["cg_jacobi_converged"] = r.converged() ? 1 : 0;
    rec.coadaptation["cg_jacobi_convergence_factor"] = r.convergence_factor;
  }

  // Estimation (counted as work: the loop needs it).
  progress(k, "estimate");
  t = Clock::now();
  NodalField u;
  std::optional<MeshTopology> topo_storage;
  ErrorEstimate zz, res, zz_energy, res_l2, interp;
  std::vector<Tensor2> Q;
  const auto estimate = [&] {
    u = fe.nodal_field();
    const MeshTopology& topo = topo_storage ? *topo_storage : topo_storage.emplace(mesh);
    zz = zz_estimate(topo, u, gradient);
    res = residual_estimate(topo, u, problem);
    zz_energy = zz_estimate(topo, u, gradient, &problem);
    res_l2 = residual_estimate_L2(mesh, res);
    Q = error_model(topo, u, hessian);
    interp = interpolation_estimate(mesh, Q, degree);
  };
  estimate();
  // The smallest estimate in the adaptation norm (the balanced stop's
  // reference: an underestimate only makes it stricter).
  const auto smallest_estimate = [&] {
    return norm == ErrorNorm::H1 ? std::min(zz.total, res.total) : std::min(res_l2.total, interp.total);
  };
  rec.times.estimate_s = seconds_since(t);
  if (c_stop > 0 && rec.solver.energy_error_estimate >= 0 && smallest_estimate() > 0) {
    // The check after the fact: against this cycle's own estimate. Off by
    // more than twice the share (the prediction was optimistic): solve on
    // from here to the share of the estimate now known, and estimate again.
    const double eta = smallest_estimate();
    double realised = rec.solver.energy_error_estimate / c_stop / eta;
    if (rec.solver.stopped_on_energy && realised > 2 * share) {
      rec.coadaptation["stopping_share_before_resolve"] = realised;
      solve_on(share * eta * c_stop, "balanced stop", "stopping_resolves");
      t = Clock::now();
      estimate();
      rec.times.estimate_s += seconds_since(t);
      const double e = rec.solver.energy_error_estimate, eta_again = smallest_estimate();
      realised = e >= 0 && eta_again > 0 ? e / c_stop / eta_again : 0.0;
    }
    rec.coadaptation["stopping_share"] = realised;
  }
  if (share > 0) {
    last_estimate = smallest_estimate();
    last_n_dofs = rec.n_dofs;
  }
  rec.coadaptation["estimate_zz_energy"] = zz_energy.total;
  rec.coadaptation["estimate_residual_L2"] = res_l2.total;
  rec.coadaptation["estimate_interpolation_L2"] = interp.total;
  const bool use_zz = file.adaptation.estimator == "zz";
  rec.estimate = use_zz ? zz.total : res.total;
  rec.coadaptation["estimate_zz"] = zz.total;
  rec.coadaptation["estimate_residual"] = res.total;

  std::vector<double> cell_error;
  if (problem.has_exact_solution()) {
    progress(k, "errors");
    const ErrorNorms e = fe.errors();
    rec.error_L2 = e.L2;
    rec.error_H1 = e.H1;
    rec.error_energy = e.energy;
    if (e.H1 > 0) rec.effectivity = *rec.estimate / e.H1;
    rec.coadaptation["effectivity_zz"] = e.H1 > 0 ? zz.total / e.H1 : 0.0;
    rec.coadaptation["effectivity_residual"] = e.H1 > 0 ? res.total / e.H1 : 0.0;
    cell_error.resize(e.cell_H1_squared.size());
    for (std::size_t i = 0; i < cell_error.size(); ++i) cell_error[i] = std::sqrt(e.cell_H1_squared[i]);
  }
  {
    const auto& vv = u.vertex_values;
    const double lo = *std::min_element(vv.begin(), vv.end()), hi = *std::max_element(vv.begin(), vv.end());
    rec.coadaptation["u_h_min"] = lo;
    rec.coadaptation["u_h_max"] = hi;
    if (bounds) {
      rec.coadaptation["bound_violations"] = count_bound_violations(vv, *bounds);
    }
  }
  // The element anisotropy (the policy's) and the M-matrix rows counted
  // above: work of the co-adapted loop.
  const auto t_quality = Clock::now();
  const QualityStats q = euclidean_quality(mesh);
  if (coadapt) rec.times.estimate_s += seconds_since(t_quality) + count_s;
  rec.times.total_s = rec.times.mesh_s + rec.times.assemble_s + rec.times.solve_s + rec.times.estimate_s;
  rec.mesh_quality.quality_min = q.quality_min;
  rec.mesh_quality.quality_mean = q.quality_mean;
  rec.mesh_quality.anisotropy_max = q.anisotropy_max;
  rec.mesh_quality.max_angle_deg = q.max_angle_deg;
  if (metric_quality) {
    rec.mesh_quality.unit_edge_fraction = metric_quality->unit_edge_fraction;
    rec.coadaptation["metric_quality_min"] = metric_quality->quality_min;
    rec.coadaptation["metric_quality_mean"] = metric_quality->quality_mean;
  }

  if (coadapt) {
    SolverObservation obs;
    obs.iterations = rec.solver.iterations;
    obs.convergence_factor = rec.solver.convergence_factor;
    // A balanced stop ended short of Solver/tolerance: the policy judges the
    // iterations the full solve would have taken, extrapolated at the last
    // iterations' rate, and the factor that count implies.
    const double tol = file.solver.tolerance;
    const double rho = rec.solver.asymptotic_factor;
    if (rec.solver.stopped_on_energy && rec.solver.relative_residual > tol && rho > 0 && rho < 1) {
      obs.iterations = rec.solver.iterations +
                       static_cast<int>(std::ceil(std::log(tol / rec.solver.relative_residual) / std::log(rho)));
      obs.convergence_factor = std::pow(tol, 1.0 / obs.iterations);
    }
    obs.balanced = rec.solver.stopped_on_energy;
    obs.iterations_done = rec.solver.iterations;
    rec.coadaptation["iterations_to_tolerance"] = obs.iterations;
    obs.converged = rec.solver.converged();
    obs.n_rows = A.n_rows;
    obs.positive_offdiagonal_rows = pos_rows;
    obs.mesh_anisotropy_max = q.anisotropy_max;
    obs.metric_quality_min = remesher_quality_min;
    obs.estimate = norm == ErrorNorm::H1 ? res.total : res_l2.total;
    if (norm == ErrorNorm::H1) obs.estimate_zz_energy = zz_energy.total;
    if (norm != ErrorNorm::H1) obs.estimate_interpolation_l2 = interp.total;
    obs.n_dofs = rec.n_dofs;
    if (const auto it = rec.coadaptation.find("bound_violations"); it != rec.coadaptation.end())
      obs.bound_violations = static_cast<int>(it->second);
    PolicyDecision d = file.coadaptation.feedback ? policy.update(obs) : PolicyDecision{"feedback off: keep", {}};
    rec.decision = d.text;
    for (const auto& [key, value] : d.numbers) rec.coadaptation[key] = value;
  } else {
    rec.decision = "error-only";
  }
  if (!remesh_note.empty()) rec.decision += "; remesher: " + remesh_note;

  if (writer && options.write_cycle_files) {
    progress(k, "write");
    const fs::path dir(options.output_dir);
    const std::string stem = "cycle-" + std::to_string(k);
    write_medit_mesh(mesh, (dir / (stem + ".mesh")).string());
    write_medit_sol({1, u.vertex_values}, (dir / (stem + ".sol")).string());
    const auto quality = triangle_qualities(mesh);
    if (file.output.vtu) {
      std::map<std::string, std::vector<double>> fields{{"quality", quality}};
      std::vector<double> eta(zz.cell_squared.size());
      for (std::size_t i = 0; i < eta.size(); ++i) eta[i] = std::sqrt(zz.cell_squared[i]);
      fields["error_indicator"] = eta;
      if (!cell_quality_metric.empty()) fields["metric_quality"] = cell_quality_metric;
      if (!cell_error.empty()) fields["error_H1"] = cell_error;
      fe.write_vtu((dir / (stem + ".vtu")).string(), fields);
    }
    if (file.output.plots) {
      const std::string svg = mesh_svg(mesh, cell_quality_metric.empty() ? quality : cell_quality_metric);
      write_file_atomically((dir / ("mesh-" + std::to_string(k) + ".svg")).string(),
                            [&](std::ostream& o) { o << svg; });
    }
  }
  report.cycles.push_back(std::move(rec));
  previous_mesh = mesh;
  previous_unit_mesh = std::move(unit_mesh);
  unit_mesh.reset();
  previous_u = u;
  previous_Q = std::move(Q);

}

AdaptiveRun::AdaptiveRun(const ProblemFile& file, const StudyOptions& options)
    : state_(std::make_unique<State>(file, options)) {}
AdaptiveRun::~AdaptiveRun() = default;
AdaptiveRun::AdaptiveRun(AdaptiveRun&&) noexcept = default;
AdaptiveRun& AdaptiveRun::operator=(AdaptiveRun&&) noexcept = default;

bool AdaptiveRun::done() const { return state_->next >= state_->n; }

void AdaptiveRun::step() {
  COADAPT_VERIFY(!done(), "AdaptiveRun::step after the last cycle");
  state_->cycle(state_->next);
  ++state_->next;
}

StudyReport AdaptiveRun::finish() {
  namespace fs = std::filesystem;
  State& s = *state_;
  if (s.writer && s.options.write_cycle_files && s.file.output.plots) {
    const std::string svg = convergence_svg(s.report, s.degree);
    write_plot(svg, (fs::path(s.options.output_dir) / "convergence.svg").string());
  }
  return std::move(s.report);
}

StudyReport run_adaptive_study(const ProblemFile& file, const StudyOptions& options) {
  AdaptiveRun run(file, options);
  while (!run.done()) run.step();
  return run.finish();
}

std::pair<StudyReport, StudyReport> run_adaptive_comparison(const ProblemFile& first,
                                                            const StudyOptions& first_options,
                                                            const ProblemFile& second,
                                                            const StudyOptions& second_options) {
  AdaptiveRun a(first, first_options);
  AdaptiveRun b(second, second_options);
  for (int k = 0; !a.done() || !b.done(); ++k) {
    // Alternate which loop goes first: neither is always the one that runs
    // on a cold cache after the other's cycle.
    AdaptiveRun& x = k % 2 == 0 ? a : b;
    AdaptiveRun& y = k % 2 == 0 ? b : a;
    if (!x.done()) x.step();
    if (!y.done()) y.step();
  }
  return {a.finish(), b.finish()};
}

}  // namespace coadapt
