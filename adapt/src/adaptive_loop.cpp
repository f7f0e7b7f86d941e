#include "coadapt/adapt/adaptive_loop.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <limits>
#include <memory>
#include <optional>
#include <sstream>
#include <tuple>

#include "coadapt/adapt/error_metric.hpp"
#include "coadapt/adapt/estimators.hpp"
#include "coadapt/adapt/policy.hpp"
#include "coadapt/adapt/recovery.hpp"
#include "coadapt/adapt/svg_plot.hpp"
#include "coadapt/common/error.hpp"
#include "coadapt/mesh/io.hpp"
#include "coadapt/mesh/quality.hpp"
#include "coadapt/mesh/remesh.hpp"
#include "coadapt/mesh/resources.hpp"
#include "coadapt/solver/fe_problem.hpp"
#include "coadapt/solver/mpi.hpp"
#include "loop_run.hpp"

namespace coadapt {

namespace {

using Clock = std::chrono::steady_clock;

// Estimator grading: an element whose indicator is this many times the
// mean's (in the norm, not squared) is under-resolved; a cycle raises a
// metric by at most e^kMaxLogGradingStep.
constexpr double kGradingExcess = 4;
constexpr double kMaxLogGradingStep = 4.6;  // 100×
double seconds_since(Clock::time_point t) {
  return std::chrono::duration<double>(Clock::now() - t).count();
}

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
    x0 = std::min(x0, p[0]), x1 = std::max(x1, p[0]), y0 = std::min(y0, p[1]),
    y1 = std::max(y1, p[1]);
  }
  if (!(k_min > 0)) return 0;
  if (norm == ErrorNorm::H1) return std::sqrt(k_min);
  const auto& spec = problem.spec();
  const bool dirichlet_everywhere =
      spec.dirichlet_markers == "all" &&
      spec.neumann_markers.find_first_not_of(" \t") == std::string::npos;
  if (!dirichlet_everywhere || !(x1 > x0) || !(y1 > y0)) return 0;
  const double pi2 = M_PI * M_PI;
  return std::sqrt(k_min * pi2 * (1 / ((x1 - x0) * (x1 - x0)) + 1 / ((y1 - y0) * (y1 - y0))));
}

}  // namespace

namespace detail {

// "lo, hi" of Problem/solution bounds, or none.
std::optional<std::array<double, 2>> parse_bounds(const std::string& text) {
  if (text.find_first_not_of(" \t") == std::string::npos) return std::nullopt;
  std::string s = text;
  std::replace(s.begin(), s.end(), ',', ' ');
  std::istringstream in(s);
  double lo, hi;
  std::string rest;
  if (!(in >> lo >> hi) || (in >> rest) || !(lo <= hi))
    throw InputError(
        detail::concat("Problem/solution bounds = '", text, "': expected 'lo, hi' with lo <= hi"));
  return std::array<double, 2>{lo, hi};
}

// Values outside [lo, hi] beyond round-off (1e-9 of the range, at least 1e-9).
int count_bound_violations(const std::vector<double>& values, const std::array<double, 2>& bounds) {
  const double tol = 1e-9 * std::max(1.0, std::abs(bounds[1] - bounds[0]));
  return static_cast<int>(std::count_if(values.begin(), values.end(), [&](double v) {
    return v < bounds[0] - tol || v > bounds[1] + tol;
  }));
}

SolverObservation observe_solve(CycleRecord& rec, double tolerance) {
  SolverObservation obs;
  obs.iterations = rec.solver.iterations;
  obs.convergence_factor = rec.solver.convergence_factor;
  const double rho = rec.solver.asymptotic_factor;
  if (rec.solver.stopped_on_energy && rec.solver.relative_residual > tolerance && rho > 0 &&
      rho < 1) {
    obs.iterations = rec.solver.iterations +
                     static_cast<int>(std::ceil(std::log(tolerance / rec.solver.relative_residual) /
                                                std::log(rho)));
    obs.convergence_factor = std::pow(tolerance, 1.0 / obs.iterations);
  }
  obs.balanced = rec.solver.stopped_on_energy;
  obs.iterations_done = rec.solver.iterations;
  rec.diagnostics.iterations_to_tolerance = obs.iterations;
  obs.converged = rec.solver.converged();
  obs.n_dofs = rec.n_dofs;
  obs.n_rows = rec.n_dofs;
  if (rec.diagnostics.bound_violations)
    obs.bound_violations = static_cast<int>(*rec.diagnostics.bound_violations);
  return obs;
}

void add_solve_on(CycleRecord& rec, const SolveReport& more) {
  rec.solver.iterations += more.iterations;
  rec.solver.status = more.status;
  rec.solver.relative_residual = more.relative_residual;
  rec.solver.energy_error_estimate = more.energy_error_estimate;
  rec.solver.stopped_on_energy = more.stopped_on_energy;
  rec.solver.asymptotic_factor = more.asymptotic_factor;
}

void set_shape_prices(SolverObservation& obs,
                      std::function<double(double a_cap, double alignment)> model_error,
                      double a_now, double alignment_now) {
  auto current = std::make_shared<std::optional<double>>();
  const auto current_error = [=]() {
    if (!*current) *current = model_error(a_now, alignment_now);
    return **current;
  };
  obs.cap_error_ratio = [=](double a_cap) {
    return model_error(a_cap, alignment_now) / current_error();
  };
  obs.alignment_error_ratio = [=](double alignment) {
    return model_error(a_now, alignment) / current_error();
  };
}

void decide(CoadaptationPolicy& policy, const SolverObservation& obs, bool feedback,
            CycleRecord& rec) {
  if (!feedback) {
    rec.decision = "feedback off: keep";
    return;
  }
  const auto t = Clock::now();
  PolicyDecision d = policy.update(obs);
  const double decide_s = seconds_since(t);
  rec.times.estimate_s += decide_s;
  rec.times.total_s += decide_s;
  rec.decision = std::move(d.text);
  rec.policy = d.numbers;
}

}  // namespace detail

using detail::count_bound_violations;
using detail::parse_bounds;

// What one cycle computes and hands from phase to phase.
struct CycleWork {
  std::optional<FeProblem> fe;
  LinearSolverOptions solver;
  double c_stop = 0;      // balanced stopping's norm factor (0: the stop is off)
  int positive_rows = 0;  // M-matrix violations by row
  double count_s = 0;     // their count's time (the co-adapted loop's work)
  NodalField u;
  std::optional<MeshTopology> topology;
  ErrorEstimate zz, residual, zz_energy, residual_l2, interpolation;
  std::vector<Tensor2> Q;  // the error model of u_h: the next metric's source
  std::vector<double> cell_error;
  QualityStats quality;
};

// One run of the loop, a cycle at a time (see AdaptiveRun). A cycle is
//   next_mesh → assemble_and_solve → diagnose_matrix → estimate → errors →
//   observe_and_decide → write → advance,
// each phase below in that order.
struct AdaptiveRun::State {
  State(const ProblemFile& f, const StudyOptions& o)
      : file(f),
        options(o),
        writer(mpi_rank() == 0),
        coadapt(f.coadaptation.enabled),
        solver_practice(f.coadaptation.enabled || f.coadaptation.baseline == "fair"),
        problem(f.problem),
        bounds(parse_bounds(f.problem.solution_bounds)),
        norm(parse_error_norm(f.adaptation.norm)),
        hessian(parse_hessian_recovery(f.adaptation.hessian_recovery)),
        gradient(parse_gradient_recovery(f.adaptation.gradient_recovery)),
        degree(f.discretization.degree),
        n(f.adaptation.cycles) {
    const double last = file.adaptation.initial_complexity *
                        std::pow(file.adaptation.complexity_growth, file.adaptation.cycles - 1);
    check_vertex_budget(
        last, solve_bytes_per_vertex(degree),
        (file.path.empty() ? std::string("problem") : file.path) +
            ": Adaptation: the last cycle's target (initial complexity × complexity "
            "growth^(cycles−1))");
    report.command = "adapt";
    report.problem = file.path.empty() ? "(embedded)" : file.path;
    report.parameters = file.entries;
    const auto t = Clock::now();
    progress(0, "initial mesh");
    mesh = initial_mesh(file);
    geometry = mesh;
    mesh_s = seconds_since(t);
    problem.check_markers(mesh);
    policy = std::make_unique<CoadaptationPolicy>(file, diffusion_anisotropy(problem, mesh));
  }

  std::vector<double> log_grading(const CycleWork& w) const;

  void progress(int k, const std::string& phase) const {
    if (options.progress)
      options.progress(
          detail::concat(coadapt ? "" : "error-only ", "cycle ", k + 1, "/", n, ": ", phase));
  }

  void cycle(int k) {
    CycleRecord rec;
    rec.cycle = k;
    CycleWork w;
    if (k > 0) next_mesh(k, rec);
    rec.n_vertices = mesh.n_vertices();
    rec.n_cells = mesh.n_triangles();
    rec.times.mesh_s = mesh_s;
    assemble_and_solve(k, rec, w);
    diagnose_matrix(k, rec, w);
    estimate(k, rec, w);
    errors(k, rec, w);
    measure_shape(rec, w);
    observe_and_decide(rec, w);
    write(k, w);
    advance(std::move(rec), w);
  }

  /// The next metric, the count it is normalised to, and the excess over
  /// that count expected of the remesher.
  struct NextMetric {
    Metric M;
    double asked = 0, expected_excess = 0;
  };
  NextMetric next_metric(int k, double target, CycleRecord& rec);
  void next_mesh(int k, CycleRecord& rec);
  void assemble_and_solve(int k, CycleRecord& rec, CycleWork& w);
  void solve_on(int k, CycleRecord& rec, CycleWork& w, double energy_tolerance, const char* why,
                CycleDiagnostics::Value CycleDiagnostics::*flag);
  void diagnose_matrix(int k, CycleRecord& rec, CycleWork& w);
  void estimate(int k, CycleRecord& rec, CycleWork& w);
  void errors(int k, CycleRecord& rec, CycleWork& w);
  void measure_shape(CycleRecord& rec, CycleWork& w);
  void observe_and_decide(CycleRecord& rec, const CycleWork& w);
  void write(int k, CycleWork& w);
  void advance(CycleRecord rec, CycleWork& w);

  const ProblemFile file;
  const StudyOptions options;
  const bool writer;
  const bool coadapt;
  // Warm start and balanced stopping: the co-adapted loop's, and the
  // error-only loop's too with the fair baseline.
  const bool solver_practice;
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
  Mesh geometry;  // the initial mesh: its boundary is the curves every remesh follows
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
  std::vector<Tensor2> previous_Q;  // error model of the previous solution
  // Estimator grading: per vertex of the previous mesh, the factor its
  // metric is multiplied by where the recovered Hessian under-resolved the
  // solution (log, accumulated over the cycles; empty: none).
  std::vector<double> previous_log_grading;
  double grading_s = 0;  // its time
  // Vertex-count feedback: the remesher's excess over the count it was
  // asked for (the normalisation counts the boundary already; what remains
  // is the coarse mesh the complexity is integrated on, and corners). The
  // estimate is the mean of the excess expected for a cycle and the one
  // measured there (exponential smoothing: the full last excess doubles the
  // cycle-to-cycle scatter when the policy changes the element shapes in
  // between), scaled by √(N_last/N_next) like a boundary effect; the metric
  // is normalised to the target divided by 1 + estimate.
  double last_asked = 0, excess_estimate = 0;
  // Balanced stopping: the previous cycle's smallest estimate in the
  // adaptation norm and its dof count.
  double last_estimate = 0;
  int last_n_dofs = 0;
};

// The Lp-optimal metric of the previous solution's error model, with the
// policy's shape targets, normalised to the count the remesher is asked for.
AdaptiveRun::State::NextMetric AdaptiveRun::State::next_metric(int k, double target,
                                                               CycleRecord& rec) {
  progress(k, detail::concat("metric (", static_cast<long>(target), " vertices)"));
  Metric M = lp_shape(previous_Q, degree, norm);
  if (!previous_log_grading.empty())
    for (std::size_t v = 0; v < M.tensors.size(); ++v)
      M.tensors[v] = std::exp(previous_log_grading[v]) * M.tensors[v];
  const ShapeTargets& shape = policy->shape();
  const double a_max = coadapt ? std::min(shape.max_anisotropy, file.adaptation.max_anisotropy)
                               : file.adaptation.max_anisotropy;
  const double expected_excess =
      last_asked > 0 ? std::clamp(excess_estimate * std::sqrt(last_asked / target), -0.3, 0.5)
                     : 0.0;
  const double asked = target / (1 + expected_excess);
  const auto normalise = [&] {
    normalise_to_vertices(previous_mesh, M, asked, file.adaptation.h_min, file.adaptation.h_max,
                          a_max);
  };
  normalise();
  // K-Delaunay mode: the vertices follow the error metric alone, the
  // connectivity comes from K⁻¹ (after the remesh).
  if (coadapt && shape.alignment > 0 && !shape.k_delaunay) {
    intersect_diffusion_alignment(previous_mesh, M, problem, shape.alignment, a_max);
    normalise();
  }
  if (file.adaptation.gradation > 1) {
    gradate(previous_mesh, M, file.adaptation.gradation);
    normalise();
  }
  rec.diagnostics.target_vertices = target;
  rec.diagnostics.asked_vertices = asked;
  return {std::move(M), asked, expected_excess};
}

void AdaptiveRun::State::next_mesh(int k, CycleRecord& rec) {
  const auto t = Clock::now();
  const double target =
      file.adaptation.initial_complexity * std::pow(file.adaptation.complexity_growth, k - 1);
  const NextMetric next = next_metric(k, target, rec);
  const double asked = next.asked;
  progress(k, "remesh");
  const BackgroundMetric background(previous_mesh, next.M);
  const ShapeTargets& shape = policy->shape();
  RemeshOptions ro;
  ro.geometry = &geometry;
  ro.acvt.iterations = coadapt ? shape.acvt_iterations : file.adaptation.acvt_iterations;
  // Exactly the target when the count ends close to it (both loops: the
  // comparison is then at equal vertex counts).
  if (file.adaptation.exact_count_tolerance > 0) {
    ro.exact_vertices = static_cast<int>(std::lround(target));
    ro.exact_tolerance = file.adaptation.exact_count_tolerance;
  }
  // K-Delaunay mode: the remesher's unit mesh of M without its ACVT; the
  // ACVT runs after the flips to K⁻¹-Delaunay, on the connectivity the
  // solver will use.
  const bool k_connectivity = coadapt && shape.k_delaunay;
  const int acvt_iterations = ro.acvt.iterations;
  if (k_connectivity) ro.acvt.iterations = 0;
  RemeshReport rr;
  mesh = remesh(previous_unit_mesh ? *previous_unit_mesh : previous_mesh, background, ro, &rr);
  if (k_connectivity) {
    // Delaunay in K⁻¹: the P1 stiffness matrix is an M-matrix (exactly for
    // a constant K), hence the discrete maximum principle.
    const AnalyticMetric k_inverse([&](const Point2& p) {
      const auto K = problem.diffusion(p);
      return inverse(Tensor2{K[0], K[1], K[2]});
    });
    unit_mesh = mesh;
    rec.diagnostics.k_delaunay_flips = static_cast<double>(delaunay_reconnect(mesh, k_inverse));
    // Then Lloyd sweeps of M's energy reconnecting Delaunay in K⁻¹: the
    // generators move to where the K⁻¹-Delaunay triangles suit M, which the
    // remesher's ACVT (reconnecting in M) cannot see. Lloyd, not L-BFGS:
    // L-BFGS's curvature pairs come from an energy that the reconnection in
    // another metric changes between steps. Exact K⁻¹ flips last (the
    // ACVT's flips test only around the vertices it moved far).
    if (acvt_iterations > 0) {
      AcvtOptions ko = ro.acvt;
      ko.method = AcvtMethod::Lloyd;
      ko.iterations = acvt_iterations;
      ko.connectivity = &k_inverse;
      optimize_acvt(mesh, background, ko);
      rec.diagnostics.k_delaunay_flips_after_acvt =
          static_cast<double>(delaunay_reconnect(mesh, k_inverse));
    }
  }
  // The remesher's own count, before the adjustment to the target.
  const double measured_excess = (mesh.n_vertices() - rr.count_adjustment) / asked - 1;
  rec.diagnostics.count_adjustment = static_cast<double>(rr.count_adjustment);
  excess_estimate =
      last_asked > 0 ? 0.5 * (next.expected_excess + measured_excess) : measured_excess;
  last_asked = asked;
  mesh_s = seconds_since(t) + grading_s;
  remesh_note = rr.status == RemeshStatus::Degraded ? rr.message : "";
  rec.remesh_message = remesh_note;
  // The policy's minimum metric quality: the remesher's own (in mesh_s).
  remesher_quality_min = rr.quality_min;
  // The mesh against its metric, sampled again: reports and pictures (not
  // counted in either loop).
  const Metric on_mesh = sample(background, mesh);
  metric_quality = measure(mesh, on_mesh);
  cell_quality_metric = metric_qualities(mesh, on_mesh);
}

void AdaptiveRun::State::assemble_and_solve(int k, CycleRecord& rec, CycleWork& w) {
  progress(k, detail::concat("assemble (", mesh.n_triangles(), " triangles)"));
  auto t = Clock::now();
  FeProblem& fe = w.fe.emplace(mesh, problem, fe_options_for(degree, file.solver));
  fe.assemble();
  rec.times.assemble_s = seconds_since(t);
  rec.n_dofs = fe.n_dofs();

  w.solver = file.solver;
  if (coadapt) w.solver.amg = policy->amg();
  progress(k, detail::concat("solve (", fe.n_dofs(), " dofs)"));
  // The initial guess is part of the solve's cost (counted in solve_s).
  t = Clock::now();
  if (solver_practice && file.coadaptation.warm_start && k > 0) {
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
  w.c_stop =
      solver_practice && share > 0 && w.solver.type == SolverType::AmgPcg && last_estimate > 0
          ? stopping_factor(problem, mesh, norm)
          : 0.0;
  if (w.c_stop > 0) {
    const double predicted =
        last_estimate * std::pow(static_cast<double>(last_n_dofs) / fe.n_dofs(), 0.5 * rate_order);
    w.solver.energy_tolerance = share * predicted * w.c_stop;
    rec.diagnostics.stopping_predicted_estimate = predicted;
    rec.diagnostics.stopping_energy_tolerance = w.solver.energy_tolerance;
  }
  const double guess_s = seconds_since(t);
  rec.solver = fe.solve(w.solver);
  rec.times.solve_s = guess_s + rec.solver.setup_s + rec.solver.solve_s;
  // The discrete maximum principle holds for the discrete solution, not for
  // every iterate: a balanced stop that leaves Problem/solution bounds
  // solves on to Solver/tolerance.
  if (bounds && rec.solver.stopped_on_energy) {
    const auto t_check = Clock::now();
    const bool outside = count_bound_violations(fe.vertex_values(), *bounds) > 0;
    rec.times.solve_s +=
        seconds_since(t_check);  // the stop's own check: the co-adapted loop's work
    if (outside) solve_on(k, rec, w, 0, "bounds", &CycleDiagnostics::stopping_bounds_resolves);
  }
}

// A balanced stop solved on from where it ended, to `energy_tolerance` (0:
// to Solver/tolerance); counted in solve_s, its iterations added.
void AdaptiveRun::State::solve_on(int k, CycleRecord& rec, CycleWork& w, double energy_tolerance,
                                  const char* why,
                                  CycleDiagnostics::Value CycleDiagnostics::*flag) {
  progress(k, detail::concat("solve on (", why, ")"));
  const auto t = Clock::now();
  LinearSolverOptions on = w.solver;
  on.energy_tolerance = energy_tolerance;
  detail::add_solve_on(rec, w.fe->solve(on));
  rec.times.solve_s += seconds_since(t);
  rec.diagnostics.*flag = 1;
}

// Diagnostics on the same matrix (not counted as work but for the M-matrix
// rows, which the policy reads).
void AdaptiveRun::State::diagnose_matrix(int k, CycleRecord& rec, CycleWork& w) {
  const auto t = Clock::now();
  const OffDiagonalCount positive = count_positive_offdiagonal(w.fe->matrix_rows());
  w.positive_rows = positive.rows;
  w.count_s = seconds_since(t);
  rec.diagnostics.positive_offdiagonal = positive.entries;
  rec.diagnostics.positive_offdiagonal_rows = w.positive_rows;
  if (file.coadaptation.cg_diagnostic_iterations > 0 && file.solver.type == SolverType::AmgPcg) {
    progress(k, "CG-Jacobi diagnostic");
    LinearSolverOptions cg;
    cg.type = SolverType::CgJacobi;
    cg.tolerance = file.solver.tolerance;
    cg.max_iterations = file.coadaptation.cg_diagnostic_iterations;
    std::vector<double> x;
    const SolveReport r = w.fe->solve_copy(cg, x);
    rec.diagnostics.cg_jacobi_iterations = r.iterations;
    rec.diagnostics.cg_jacobi_converged = r.converged() ? 1 : 0;
    rec.diagnostics.cg_jacobi_convergence_factor = r.convergence_factor;
  }
}

// Estimation (counted as work: the loop needs it), and the balanced stop's
// check against this cycle's own estimate.
void AdaptiveRun::State::estimate(int k, CycleRecord& rec, CycleWork& w) {
  progress(k, "estimate");
  auto t = Clock::now();
  // A distributed system: every rank holds u_h and the mesh, and the
  // recoveries and integrals are split over the ranks (the same values).
  const bool collective = w.fe->is_distributed();
  const auto run = [&] {
    w.u = w.fe->nodal_field();
    const MeshTopology& topo = w.topology ? *w.topology : w.topology.emplace(mesh);
    std::tie(w.zz, w.zz_energy) = zz_estimates(topo, w.u, gradient, problem, collective);
    w.residual = residual_estimate(topo, w.u, problem, collective);
    w.residual_l2 = residual_estimate_L2(mesh, w.residual);
    w.Q = error_model(topo, w.u, hessian, collective);
    w.interpolation = interpolation_estimate(mesh, w.Q, degree);
  };
  run();
  // The smallest estimate in the adaptation norm (the balanced stop's
  // reference: an underestimate only makes it stricter).
  const auto smallest = [&] {
    return norm == ErrorNorm::H1 ? std::min(w.zz.total, w.residual.total)
                                 : std::min(w.residual_l2.total, w.interpolation.total);
  };
  rec.times.estimate_s = seconds_since(t);
  const double share = file.coadaptation.stopping_share;
  if (w.c_stop > 0 && rec.solver.energy_error_estimate >= 0 && smallest() > 0) {
    // Off by more than twice the share (the prediction was optimistic):
    // solve on to the share of the estimate now known, and estimate again.
    const double eta = smallest();
    double realised = rec.solver.energy_error_estimate / w.c_stop / eta;
    if (rec.solver.stopped_on_energy && realised > 2 * share) {
      rec.diagnostics.stopping_share_before_resolve = realised;
      solve_on(k, rec, w, share * eta * w.c_stop, "balanced stop",
               &CycleDiagnostics::stopping_resolves);
      t = Clock::now();
      run();
      rec.times.estimate_s += seconds_since(t);
      const double e = rec.solver.energy_error_estimate, eta_again = smallest();
      realised = e >= 0 && eta_again > 0 ? e / w.c_stop / eta_again : 0.0;
    }
    rec.diagnostics.stopping_share = realised;
  }
  if (share > 0) {
    last_estimate = smallest();
    last_n_dofs = rec.n_dofs;
  }
  auto& d = rec.diagnostics;
  d.estimate_zz_energy = w.zz_energy.total;
  d.estimate_residual_L2 = w.residual_l2.total;
  d.estimate_interpolation_L2 = w.interpolation.total;
  d.estimate_zz = w.zz.total;
  d.estimate_residual = w.residual.total;
  rec.estimate = file.adaptation.estimator == "zz" ? w.zz.total : w.residual.total;
}

// The exact errors (reports only) and the discrete solution's range.
void AdaptiveRun::State::errors(int k, CycleRecord& rec, CycleWork& w) {
  auto& d = rec.diagnostics;
  if (problem.has_exact_solution()) {
    progress(k, "errors");
    const ErrorNorms e = w.fe->errors();
    rec.error_L2 = e.L2;
    rec.error_H1 = e.H1;
    rec.error_energy = e.energy;
    if (e.H1 > 0) rec.effectivity = *rec.estimate / e.H1;
    d.effectivity_zz = e.H1 > 0 ? w.zz.total / e.H1 : 0.0;
    d.effectivity_residual = e.H1 > 0 ? w.residual.total / e.H1 : 0.0;
    w.cell_error.resize(e.cell_H1_squared.size());
    for (std::size_t i = 0; i < w.cell_error.size(); ++i)
      w.cell_error[i] = std::sqrt(e.cell_H1_squared[i]);
  }
  const auto& vv = w.u.vertex_values;
  d.u_h_min = *std::min_element(vv.begin(), vv.end());
  d.u_h_max = *std::max_element(vv.begin(), vv.end());
  if (bounds) d.bound_violations = count_bound_violations(vv, *bounds);
}

// The element shape (the policy's anisotropy, counted as the co-adapted
// loop's work with the M-matrix rows) and the cycle's total.
void AdaptiveRun::State::measure_shape(CycleRecord& rec, CycleWork& w) {
  const auto t = Clock::now();
  w.quality = euclidean_quality(mesh);
  if (coadapt) rec.times.estimate_s += seconds_since(t) + w.count_s;
  rec.times.total_s =
      rec.times.mesh_s + rec.times.assemble_s + rec.times.solve_s + rec.times.estimate_s;
  rec.mesh_quality.quality_min = w.quality.quality_min;
  rec.mesh_quality.quality_mean = w.quality.quality_mean;
  rec.mesh_quality.anisotropy_max = w.quality.anisotropy_max;
  rec.mesh_quality.max_angle_deg = w.quality.max_angle_deg;
  if (metric_quality) {
    rec.mesh_quality.unit_edge_fraction = metric_quality->unit_edge_fraction;
    rec.mesh_quality.alignment_max = metric_quality->alignment_max;
    rec.mesh_quality.alignment_l2 = metric_quality->alignment_l2;
    rec.mesh_quality.equidistribution_max = metric_quality->equidistribution_max;
    rec.mesh_quality.equidistribution_l2 = metric_quality->equidistribution_l2;
    rec.diagnostics.metric_quality_min = metric_quality->quality_min;
    rec.diagnostics.metric_quality_mean = metric_quality->quality_mean;
  }
}

// What the solver measured goes to the policy, which sets the next cycle's
// shape targets and AMG parameters.
void AdaptiveRun::State::observe_and_decide(CycleRecord& rec, const CycleWork& w) {
  if (!coadapt) {
    rec.decision = "error-only";
  } else {
    SolverObservation obs = detail::observe_solve(rec, file.solver.tolerance);
    obs.positive_offdiagonal_rows = w.positive_rows;
    obs.mesh_anisotropy_max = w.quality.anisotropy_max;
    obs.metric_quality_min = remesher_quality_min;
    obs.estimate = norm == ErrorNorm::H1 ? w.residual.total : w.residual_l2.total;
    if (norm == ErrorNorm::H1) obs.estimate_zz_energy = w.zz_energy.total;
    if (norm != ErrorNorm::H1) obs.estimate_interpolation_l2 = w.interpolation.total;
    // The prices of shape steps: the continuous model's error of the next
    // metric's shape (from this solution's error model) with the step over
    // without, at equal complexity.
    const ShapeTargets& now = policy->shape();
    const double a_now = std::min(now.max_anisotropy, file.adaptation.max_anisotropy);
    const auto model_error = [this, &w](double a_cap, double alignment) {
      Metric M = lp_shape(w.Q, degree, norm);
      for (auto& t : M.tensors) t = bound(t, 1e-150, 1e150, a_cap);
      if (alignment > 0) intersect_diffusion_alignment(mesh, M, problem, alignment, a_cap);
      return model_error_at_equal_complexity(mesh, w.Q, M, degree, norm);
    };
    detail::set_shape_prices(obs, model_error, a_now, now.k_delaunay ? 0.0 : now.alignment);
    detail::decide(*policy, obs, file.coadaptation.feedback, rec);
  }
  if (!remesh_note.empty()) rec.decision += "; remesher: " + remesh_note;
}

// The cycle's files: mesh, solution, VTU and the mesh drawn.
void AdaptiveRun::State::write(int k, CycleWork& w) {
  namespace fs = std::filesystem;
  // A distributed system's VTU is written by every rank (its own cells).
  const bool every_rank = file.output.vtu && w.fe->is_distributed();
  if (!options.write_cycle_files || (!writer && !every_rank)) return;
  progress(k, "write");
  const fs::path dir(options.output_dir);
  const std::string stem = "cycle-" + std::to_string(k);
  if (writer) {
    write_medit_mesh(mesh, (dir / (stem + ".mesh")).string());
    write_medit_sol({1, w.u.vertex_values}, (dir / (stem + ".sol")).string());
  }
  const auto quality = triangle_qualities(mesh);
  if (file.output.vtu) {
    std::map<std::string, std::vector<double>> fields{{"quality", quality}};
    std::vector<double> eta(w.zz.cell_squared.size());
    for (std::size_t i = 0; i < eta.size(); ++i) eta[i] = std::sqrt(w.zz.cell_squared[i]);
    fields["error_indicator"] = eta;
    if (!cell_quality_metric.empty()) fields["metric_quality"] = cell_quality_metric;
    if (!w.cell_error.empty()) fields["error_H1"] = w.cell_error;
    w.fe->write_vtu((dir / (stem + ".vtu")).string(), fields);
  }
  if (writer && file.output.plots) {
    const std::string svg =
        mesh_svg(mesh, cell_quality_metric.empty() ? quality : cell_quality_metric);
    write_file_atomically((dir / ("mesh-" + std::to_string(k) + ".svg")).string(),
                          [&](std::ostream& o) { o << svg; });
  }
}

// Estimator grading (Adaptation/estimator grading): where an element's
// indicator exceeds kGradingExcess times the mean, the recovered Hessian
// under-resolves the solution there (a point or line singularity, whose
// derivatives no patch fit sees); the metric at its vertices is raised by
// the factor that would equidistribute it, (η_K²/(kGradingExcess² η̄²))^{1/(r+1)}
// (η_K² ∝ h^{2r+2} at a fixed solution), and the factors accumulate from cycle
// to cycle (carried to the new mesh by interpolation) so that the grading
// keeps deepening as the singularity demands; where every triangle at a
// graded vertex is below the mean, the factor falls back the same way.
// The factor is at least 1: the Hessian metric is never coarsened.
std::vector<double> AdaptiveRun::State::log_grading(const CycleWork& w) const {
  const ErrorEstimate& eta = norm == ErrorNorm::H1 ? w.residual : w.residual_l2;
  const int nt = mesh.n_triangles();
  if (eta.cell_squared.size() != static_cast<std::size_t>(nt) || nt == 0) return {};
  double mean = 0;
  for (const double e : eta.cell_squared) mean += e;
  mean /= nt;
  std::vector<double> log_g(mesh.n_vertices(), 0.0);
  // Carried from the previous mesh.
  if (!previous_log_grading.empty()) {
    const PointLocator locator(previous_mesh);
    int hint = -1;
    for (int v = 0; v < mesh.n_vertices(); ++v)
      log_g[v] = locator.interpolate(previous_log_grading, mesh.points[v], hint);
  }
  if (!(mean > 0)) return log_g;
  const int r = norm == ErrorNorm::H1 ? degree : degree + 1;
  // Per vertex, the largest share η_K²/η̄² of its triangles.
  std::vector<double> share(mesh.n_vertices(), 0.0);
  for (int t = 0; t < nt; ++t)
    for (const int v : mesh.triangles[t]) share[v] = std::max(share[v], eta.cell_squared[t] / mean);
  const double excess_share = kGradingExcess * kGradingExcess;
  for (int v = 0; v < mesh.n_vertices(); ++v) {
    if (share[v] > excess_share) {
      log_g[v] += std::min(std::log(share[v] / excess_share) / (r + 1), kMaxLogGradingStep);
    } else if (share[v] < 1 && log_g[v] > 0) {
      // Graded past what the indicators now ask for (every triangle at the
      // vertex below the mean): give some back, so that the factors track
      // the singularity instead of only growing.
      log_g[v] = std::max(0.0, log_g[v] + std::max(std::log(std::max(share[v], 1e-300)) / (r + 1),
                                                   -kMaxLogGradingStep));
    }
  }
  return log_g;
}

// This cycle becomes the previous one.
void AdaptiveRun::State::advance(CycleRecord rec, CycleWork& w) {
  if (file.adaptation.estimator_grading) {
    // The next metric's work: counted in the next cycle's mesh_s.
    const auto t = Clock::now();
    std::vector<double> g = log_grading(w);
    previous_log_grading = std::move(g);
    grading_s = seconds_since(t);
  }
  report.cycles.push_back(std::move(rec));
  previous_mesh = mesh;
  previous_unit_mesh = std::move(unit_mesh);
  unit_mesh.reset();
  previous_u = std::move(w.u);
  previous_Q = std::move(w.Q);
}

AdaptiveRun::AdaptiveRun(const ProblemFile& file, const StudyOptions& options) {
  if (file.problem.dimension == 3)
    run3_ = detail::make_loop3(file, options);
  else
    state_ = std::make_unique<State>(file, options);
}
AdaptiveRun::~AdaptiveRun() = default;
AdaptiveRun::AdaptiveRun(AdaptiveRun&&) noexcept = default;
AdaptiveRun& AdaptiveRun::operator=(AdaptiveRun&&) noexcept = default;

bool AdaptiveRun::done() const { return run3_ ? run3_->done() : state_->next >= state_->n; }

void AdaptiveRun::step() {
  if (run3_) return run3_->step();
  COADAPT_VERIFY(!done(), "AdaptiveRun::step after the last cycle");
  state_->cycle(state_->next);
  ++state_->next;
}

StudyReport AdaptiveRun::finish() {
  namespace fs = std::filesystem;
  if (run3_) return run3_->finish();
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
