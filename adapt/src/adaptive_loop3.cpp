// The adaptation loop on tetrahedra (P1), phase by phase as in 2D: the next
// mesh (the Lq-optimal metric of the recovered Hessian with the policy's
// shape targets, realised by the tetrahedral remesher), assembly and the
// solve (warm start, balanced stop), the M-matrix rows, estimation, the
// exact errors, the element shape, the policy's decision, the cycle files.
#include <algorithm>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <limits>
#include <memory>
#include <optional>

#include "coadapt/adapt/error_metric3.hpp"
#include "coadapt/adapt/policy.hpp"
#include "coadapt/adapt/recovery3.hpp"
#include "coadapt/adapt/svg_plot.hpp"
#include "coadapt/common/error.hpp"
#include "coadapt/mesh/remesh3.hpp"
#include "coadapt/mesh/resources.hpp"
#include "coadapt/mesh/tetmesh.hpp"
#include "coadapt/mesh/volume_domain.hpp"
#include "coadapt/solver/fe_problem3.hpp"
#include "coadapt/solver/mpi.hpp"
#include "cycle_records.hpp"
#include "loop_run.hpp"

namespace coadapt::detail {

namespace {

using Clock = std::chrono::steady_clock;

// Estimator grading, as in 2D (adaptive_loop.cpp): an element whose
// indicator is this many times the mean's is under-resolved; a cycle raises
// a metric by at most e^kMaxLogGradingStep.
constexpr double kGradingExcess = 4;
constexpr double kMaxLogGradingStep = 4.6;  // 100×
// A remesh whose count misses the target by more than this share is done
// again with the metric rescaled.
constexpr double kCountMiss = 0.25;
double seconds_since(Clock::time_point t) {
  return std::chrono::duration<double>(Clock::now() - t).count();
}

// Balanced stopping's norm factor in 3D, as in 2D (adaptive_loop.cpp):
// ‖e‖_A ≥ √k_min |e|_H1, and with Dirichlet conditions everywhere |e|²_H1 ≥
// π²(1/W² + 1/H² + 1/D²) ‖e‖²_L2 on a W × H × D bounding box.
double stopping_factor3(const Problem& problem, const VolumeMesh& mesh, ErrorNorm norm) {
  if (norm == ErrorNorm::Linf) return 0;
  double k_min = std::numeric_limits<double>::infinity();
  Point3 lo{k_min, k_min, k_min}, hi{-k_min, -k_min, -k_min};
  for (const auto& p : mesh.points) {
    const auto K = problem.diffusion(p);
    k_min = std::min(k_min, eigen3({K[0], K[1], K[2], K[3], K[4], K[5]}).lambda[2]);
    for (int i = 0; i < 3; ++i) lo[i] = std::min(lo[i], p[i]), hi[i] = std::max(hi[i], p[i]);
  }
  if (!(k_min > 0)) return 0;
  if (norm == ErrorNorm::H1) return std::sqrt(k_min);
  const auto& spec = problem.spec();
  const bool dirichlet_everywhere =
      spec.dirichlet_markers == "all" &&
      spec.neumann_markers.find_first_not_of(" \t") == std::string::npos;
  double s = 0;
  for (int i = 0; i < 3; ++i) {
    if (!(hi[i] > lo[i])) return 0;
    s += 1 / ((hi[i] - lo[i]) * (hi[i] - lo[i]));
  }
  return dirichlet_everywhere ? std::sqrt(k_min * M_PI * M_PI * s) : 0.0;
}

// What one cycle computes and hands from phase to phase.
struct CycleWork3 {
  std::optional<FeProblem3> fe;
  LinearSolverOptions solver;
  double c_stop = 0;      // balanced stopping's norm factor (0: off)
  int positive_rows = 0;  // M-matrix violations by row
  double count_s = 0;     // their count's time (the co-adapted loop's work)
  std::vector<double> u;  // u_h at the vertices
  std::vector<double> indicator;
  std::vector<Tensor3> Q;  // the error model: the next metric's source
  ErrorEstimate interpolation, residual, residual_l2;
  double zz = 0;  // the ZZ estimate (H¹)
  double anisotropy_max = 1;
  // The 99th percentile: the policy's element anisotropy on tetrahedra,
  // where the remesher's worst few (slivers, needles, whatever the metric)
  // set the maximum but not the operator AMG sees.
  double anisotropy_p99 = 1;
};

class Loop3 final : public LoopRun {
 public:
  Loop3(const ProblemFile& f, const StudyOptions& o)
      : file_(f),
        options_(o),
        writer_(mpi_rank() == 0),
        coadapt_(f.coadaptation.enabled),
        solver_practice_(f.coadaptation.enabled || f.coadaptation.baseline == "fair"),
        problem_(f.problem),
        bounds_(parse_bounds(f.problem.solution_bounds)),
        norm_(parse_error_norm(f.adaptation.norm)),
        n_(f.adaptation.cycles) {
    const std::string name = file_.path.empty() ? std::string("problem") : file_.path;
    COADAPT_CHECK(file_.discretization.degree == 1, name,
                  ": Discretization/degree = 2: the 3D adaptation loop is P1 for now "
                  "(`coadapt solve` runs P2 on tetrahedra)");
    const auto& a = file_.adaptation;
    const double last = a.initial_complexity * std::pow(a.complexity_growth, n_ - 1);
    check_vertex_budget(last, solve_bytes_per_vertex(1, 3),
                        name +
                            ": Adaptation: the last cycle's target (initial complexity × "
                            "complexity growth^(cycles−1))");
    report_.command = "adapt";
    report_.dimension = 3;
    report_.problem = file_.path.empty() ? "(embedded)" : file_.path;
    report_.parameters = file_.entries;
    const auto t = Clock::now();
    progress(0, "initial mesh");
    mesh_ = initial_volume_mesh(file_);
    problem_.check_markers(mesh_);
    mesh_s_ = seconds_since(t);
    policy_ =
        std::make_unique<CoadaptationPolicy>(file_, diffusion_anisotropy3(problem_, mesh_), 3);
  }

  bool done() const override { return next_ >= n_; }

  void step() override {
    COADAPT_VERIFY(!done(), "AdaptiveRun::step after the last cycle");
    cycle(next_++);
  }

  StudyReport finish() override {
    namespace fs = std::filesystem;
    if (writer_ && options_.write_cycle_files && file_.output.plots)
      write_plot(convergence_svg(report_, 1),
                 (fs::path(options_.output_dir) / "convergence.svg").string());
    return std::move(report_);
  }

 private:
  void progress(int k, const std::string& phase) const {
    if (options_.progress)
      options_.progress(
          concat(coadapt_ ? "" : "error-only ", "cycle ", k + 1, "/", n_, ": ", phase));
  }

  void cycle(int k) {
    CycleRecord rec;
    rec.cycle = k;
    CycleWork3 w;
    if (k > 0) next_mesh(k, rec);
    rec.n_vertices = mesh_.n_vertices();
    rec.n_cells = mesh_.n_tetrahedra();
    rec.times.mesh_s = mesh_s_;
    assemble_and_solve(k, rec, w);
    diagnose_matrix(rec, w);
    estimate(k, rec, w);
    errors(k, rec, w);
    measure_shape(rec, w);
    observe_and_decide(rec, w);
    write(k, w);
    advance(std::move(rec), w);
  }

  // The metric of the previous solution's error model at the next vertex
  // count, with the policy's anisotropy cap and K⁻¹ alignment, graded,
  // realised by the remesher. What it delivers against the prediction
  // varies with the problem, so it is fed forward to the next request.
  void next_mesh(int k, CycleRecord& rec) {
    const auto t = Clock::now();
    const auto& a = file_.adaptation;
    const double target = a.initial_complexity * std::pow(a.complexity_growth, k - 1);
    progress(k, concat("metric and remesh (", static_cast<long>(target), " vertices)"));
    const ShapeTargets& shape = policy_->shape();
    const double a_max =
        coadapt_ ? std::min(shape.max_anisotropy, a.max_anisotropy) : a.max_anisotropy;
    const double request = target / count_ratio_;
    Metric3 metric = lp_shape3(previous_Q_, norm_);
    if (!previous_log_grading_.empty())
      for (std::size_t v = 0; v < metric.tensors.size(); ++v)
        metric.tensors[v] = std::exp(previous_log_grading_[v]) * metric.tensors[v];
    const auto normalise = [&] {
      normalise_to_vertices3(previous_mesh_, metric, request, a.h_min, a.h_max, a_max);
    };
    normalise();
    if (coadapt_ && shape.alignment > 0) {
      intersect_diffusion_alignment3(previous_mesh_, metric, problem_, shape.alignment, a_max);
      normalise();
    }
    // The gradation only adds vertices: scale, grade, scale again.
    if (a.gradation > 1) {
      gradate(previous_mesh_, metric, a.gradation);
      normalise();
    }
    rec.diagnostics.target_vertices = target;
    rec.diagnostics.asked_vertices = request;
    const BackgroundMetric3 field(previous_mesh_, metric, "the cycle's metric");
    Remesh3Report rr;
    Remesh3Options ro;
    // Exactly the target when the count ends close to it (both loops: the
    // comparison is then at equal vertex counts, as in 2D).
    if (a.exact_count_tolerance > 0) {
      ro.exact_vertices = static_cast<int>(std::lround(target));
      ro.exact_tolerance = a.exact_count_tolerance;
    }
    // A count far off the target is the metric's complexity under-sampled
    // by the previous mesh (a sharp metric at a singularity, seen at its
    // vertices only): once, the metric is rescaled by what the remesh
    // delivered and the remesh done again, as `coadapt remesh --vertices`
    // does.
    double scale = 1;
    double natural = 0;  // the count the metric gave, before the exact-count adjustment
    for (int corrections = 0;; ++corrections) {
      mesh_ = remesh3(
          previous_mesh_, [&](const Point3& p) { return scale * field(p); }, ro, &rr);
      natural = static_cast<double>(mesh_.n_vertices() - rr.count_adjustment);
      if (corrections == 1 || std::abs(natural / target - 1) <= kCountMiss) {
        if (corrections > 0) rec.diagnostics.count_corrections = corrections;
        break;
      }
      progress(k, concat("remesh again (", static_cast<long>(natural), " vertices for ",
                         static_cast<long>(target), ")"));
      scale *= std::pow(target / natural, 2.0 / 3.0);
    }
    if (rr.count_adjustment != 0)
      rec.diagnostics.count_adjustment = static_cast<double>(rr.count_adjustment);
    unit_edge_fraction_ = rr.quality.unit_edge_fraction;
    metric_quality_min_ = rr.quality.quality_min;
    // The remesher's bias fed forward, within a factor of 2: beyond, the
    // miss is the metric's (one the remesher cannot follow), not a bias,
    // and fed forward whole it would throw the next cycle's count as far
    // the other way.
    count_ratio_ = std::clamp(count_ratio_ * natural / target / std::pow(scale, 1.5), 0.5, 2.0);
    mesh_s_ = seconds_since(t) + grading_s_;
  }

  void assemble_and_solve(int k, CycleRecord& rec, CycleWork3& w) {
    progress(k, concat("assemble (", mesh_.n_tetrahedra(), " tetrahedra)"));
    auto t = Clock::now();
    FeProblem3& fe = w.fe.emplace(mesh_, problem_, FeOptions{1});
    fe.assemble();
    rec.times.assemble_s = seconds_since(t);
    rec.n_dofs = fe.n_dofs();

    w.solver = file_.solver;
    if (coadapt_) w.solver.amg = policy_->amg();
    progress(k, concat("solve (", fe.n_dofs(), " dofs)"));
    t = Clock::now();
    if (solver_practice_ && file_.coadaptation.warm_start && k > 0) {
      const TetLocator locator(previous_mesh_);
      fe.set_initial_guess([&](const Point3& p) { return locator.interpolate(previous_u_, p); });
    }
    // Balanced stopping: an algebraic error of `share` × the discretization
    // error the previous estimate predicts at this size (η N^{r/3} constant).
    const double share = file_.coadaptation.stopping_share;
    const int rate_order = norm_ == ErrorNorm::H1 ? 1 : 2;
    w.c_stop =
        solver_practice_ && share > 0 && w.solver.type == SolverType::AmgPcg && last_estimate_ > 0
            ? stopping_factor3(problem_, mesh_, norm_)
            : 0.0;
    if (w.c_stop > 0) {
      const double predicted =
          last_estimate_ *
          std::pow(static_cast<double>(last_n_dofs_) / fe.n_dofs(), rate_order / 3.0);
      w.solver.energy_tolerance = share * predicted * w.c_stop;
      rec.diagnostics.stopping_predicted_estimate = predicted;
      rec.diagnostics.stopping_energy_tolerance = w.solver.energy_tolerance;
    }
    const double guess_s = seconds_since(t);
    rec.solver = fe.solve(w.solver);
    rec.times.solve_s = guess_s + rec.solver.setup_s + rec.solver.solve_s;
    // The discrete maximum principle holds for the discrete solution, not
    // for every iterate: a balanced stop outside Problem/solution bounds
    // solves on to Solver/tolerance (the check is the stop's own work).
    if (bounds_ && rec.solver.stopped_on_energy) {
      const auto t_check = Clock::now();
      const bool outside = count_bound_violations(fe.vertex_values(), *bounds_) > 0;
      rec.times.solve_s += seconds_since(t_check);
      if (outside) solve_on(k, rec, w, 0, "bounds", &CycleDiagnostics::stopping_bounds_resolves);
    }
  }

  // A balanced stop solved on from where it ended, to `energy_tolerance`
  // (0: to Solver/tolerance); counted in solve_s, its iterations added.
  void solve_on(int k, CycleRecord& rec, CycleWork3& w, double energy_tolerance, const char* why,
                CycleDiagnostics::Value CycleDiagnostics::*flag) {
    progress(k, concat("solve on (", why, ")"));
    const auto t = Clock::now();
    LinearSolverOptions on = w.solver;
    on.energy_tolerance = energy_tolerance;
    add_solve_on(rec, w.fe->solve(on));
    rec.times.solve_s += seconds_since(t);
    rec.diagnostics.*flag = 1;
  }

  // The M-matrix rows (the policy reads them: the co-adapted loop's work).
  void diagnose_matrix(CycleRecord& rec, CycleWork3& w) {
    const auto t = Clock::now();
    const OffDiagonalCount positive = count_positive_offdiagonal(w.fe->matrix());
    w.positive_rows = positive.rows;
    w.count_s = seconds_since(t);
    rec.diagnostics.positive_offdiagonal = positive.entries;
    rec.diagnostics.positive_offdiagonal_rows = positive.rows;
  }

  // ZZ and the residual estimate (H¹), the residual's L² version and the
  // Hessian's interpolation estimate (L²), and the balanced stop's check
  // against them: a stop off by more than twice its share solves on to the
  // share of the estimate now known.
  void estimate(int k, CycleRecord& rec, CycleWork3& w) {
    progress(k, "estimate");
    const auto run = [&] {
      w.u = w.fe->vertex_values();
      Recovered3 rd;
      w.indicator = record_estimate3(mesh_, w.u, rec, &rd);
      w.zz = *rec.estimate;
      w.residual = record_residual3(mesh_, w.u, problem_, file_.adaptation.estimator, w.zz, rec,
                                    &w.residual_l2);
      const auto t = Clock::now();
      w.Q = error_model3(rd.hessian);
      w.interpolation = interpolation_estimate3(mesh_, w.Q);
      return seconds_since(t) + rec.times.estimate_s;
    };
    double estimate_s = run();
    // The smallest estimate in the adaptation norm, as in 2D (the balanced
    // stop's reference: an underestimate only makes it stricter).
    const auto smallest = [&] {
      return norm_ == ErrorNorm::H1 ? std::min(w.zz, w.residual.total)
                                    : std::min(w.residual_l2.total, w.interpolation.total);
    };
    const double share = file_.coadaptation.stopping_share;
    if (w.c_stop > 0 && rec.solver.energy_error_estimate >= 0 && smallest() > 0) {
      double realised = rec.solver.energy_error_estimate / w.c_stop / smallest();
      if (rec.solver.stopped_on_energy && realised > 2 * share) {
        rec.diagnostics.stopping_share_before_resolve = realised;
        solve_on(k, rec, w, share * smallest() * w.c_stop, "balanced stop",
                 &CycleDiagnostics::stopping_resolves);
        estimate_s += run();
        const double e = rec.solver.energy_error_estimate, eta = smallest();
        realised = e >= 0 && eta > 0 ? e / w.c_stop / eta : 0.0;
      }
      rec.diagnostics.stopping_share = realised;
    }
    if (share > 0) {
      last_estimate_ = smallest();
      last_n_dofs_ = rec.n_dofs;
    }
    rec.times.estimate_s = estimate_s;
    rec.diagnostics.estimate_interpolation_L2 = w.interpolation.total;
  }

  // The exact errors (reports only) and the discrete solution's range.
  void errors(int k, CycleRecord& rec, const CycleWork3& w) {
    rec.diagnostics.u_h_min = *std::min_element(w.u.begin(), w.u.end());
    rec.diagnostics.u_h_max = *std::max_element(w.u.begin(), w.u.end());
    if (bounds_) rec.diagnostics.bound_violations = count_bound_violations(w.u, *bounds_);
    if (!problem_.has_exact_solution()) return;
    progress(k, "errors");
    record_errors(*w.fe, rec);
    if (rec.error_H1 && *rec.error_H1 > 0) {
      rec.effectivity = *rec.estimate / *rec.error_H1;
      rec.diagnostics.effectivity_zz = w.zz / *rec.error_H1;
      rec.diagnostics.effectivity_residual = w.residual.total / *rec.error_H1;
    }
  }

  // The element shape (the policy's anisotropy: the co-adapted loop's work
  // with the M-matrix rows) and the cycle's total.
  void measure_shape(CycleRecord& rec, CycleWork3& w) {
    const auto t = Clock::now();
    const TetAnisotropy a = tet_anisotropy_stats(mesh_);
    w.anisotropy_max = a.max;
    w.anisotropy_p99 = a.p99;
    if (coadapt_) rec.times.estimate_s += seconds_since(t) + w.count_s;
    record_quality3(mesh_, rec);
    rec.mesh_quality.anisotropy_max = w.anisotropy_max;
    if (unit_edge_fraction_) rec.mesh_quality.unit_edge_fraction = *unit_edge_fraction_;
    if (metric_quality_min_) rec.diagnostics.metric_quality_min = *metric_quality_min_;
    rec.times.total_s =
        rec.times.mesh_s + rec.times.assemble_s + rec.times.solve_s + rec.times.estimate_s;
  }

  // What the solver measured goes to the policy (the 2D rules, priced with
  // the 3D error model), which sets the next cycle's shape targets and AMG
  // parameters.
  void observe_and_decide(CycleRecord& rec, const CycleWork3& w) {
    if (!coadapt_) {
      rec.decision = "error-only";
      return;
    }
    SolverObservation obs = observe_solve(rec, file_.solver.tolerance);
    obs.positive_offdiagonal_rows = w.positive_rows;
    obs.mesh_anisotropy_max = w.anisotropy_p99;
    obs.metric_quality_min = metric_quality_min_.value_or(1.0);
    // The guard's estimates, as in 2D: the residual (reliable where ZZ
    // underestimates, at singularities) beside ZZ in H¹ (here the
    // gradient's, not K-weighted), beside the interpolation estimate in L².
    obs.estimate = norm_ == ErrorNorm::H1 ? w.residual.total : w.residual_l2.total;
    if (norm_ == ErrorNorm::H1) obs.estimate_zz_energy = w.zz;
    if (norm_ != ErrorNorm::H1) obs.estimate_interpolation_l2 = w.interpolation.total;
    // The prices of shape steps: the continuous model's error of the next
    // metric's shape with the step over without, at equal complexity.
    const ShapeTargets& now = policy_->shape();
    const double a_now = std::min(now.max_anisotropy, file_.adaptation.max_anisotropy);
    const auto model_error = [this, &w](double a_cap, double alignment) {
      Metric3 M = lp_shape3(w.Q, norm_);
      for (auto& t : M.tensors) t = bound(t, 1e-150, 1e150, a_cap);
      if (alignment > 0) intersect_diffusion_alignment3(mesh_, M, problem_, alignment, a_cap);
      return model_error_at_equal_complexity3(mesh_, w.Q, M, norm_);
    };
    set_shape_prices(obs, model_error, a_now, now.alignment);
    decide(*policy_, obs, file_.coadaptation.feedback, rec);
  }

  void write(int k, const CycleWork3& w) {
    if (!writer_ || !options_.write_cycle_files) return;
    progress(k, "write");
    std::vector<double> residual(w.residual.cell_squared.size());
    for (std::size_t t = 0; t < residual.size(); ++t)
      residual[t] = std::sqrt(w.residual.cell_squared[t]);
    write_cycle_files3(options_.output_dir, k, mesh_, *w.fe,
                       {{"indicator", w.indicator}, {"residual", residual}}, file_.output);
  }

  // Estimator grading (Adaptation/estimator grading), the 2D rule on
  // tetrahedra: where a tetrahedron's interpolation indicator exceeds
  // kGradingExcess times the mean, the recovered Hessian under-resolves the
  // solution there; the metric at its vertices is raised by the factor that
  // would equidistribute it, (η_K²/(kGradingExcess² η̄²))^{2/7} (the L²
  // indicator η_K² ∝ h^{2r+3} = h⁷ at a fixed solution in 3D, the metric
  // ∝ h⁻²), accumulated over the cycles (carried by interpolation) and
  // given back where every tetrahedron at a graded vertex is below the
  // mean. L² and L∞ only. In H¹ the metric
  // |H| already grades a point singularity like Fichera's at the optimal
  // rate, and the rule would only pile vertices on it: its residual
  // indicators at the corner stay above the mean whatever the mesh, so the
  // factors accumulate, and ZZ's, which underestimate there, raise the
  // metric faster than the remesher can follow.
  std::vector<double> log_grading(const CycleWork3& w) const {
    const int nt = mesh_.n_tetrahedra();
    const std::vector<double>& eta2 = w.interpolation.cell_squared;
    if (norm_ == ErrorNorm::H1 || static_cast<int>(eta2.size()) != nt || nt == 0) return {};
    double mean = 0;
    for (const double e : eta2) mean += e;
    mean /= nt;
    std::vector<double> log_g(mesh_.n_vertices(), 0.0);
    if (!previous_log_grading_.empty()) {
      const TetLocator locator(previous_mesh_);
      for (int v = 0; v < mesh_.n_vertices(); ++v)
        log_g[v] = locator.interpolate(previous_log_grading_, mesh_.points[v]);
    }
    if (!(mean > 0)) return log_g;
    const double power = 2.0 / 7;
    std::vector<double> share(mesh_.n_vertices(), 0.0);
    for (int t = 0; t < nt; ++t)
      for (const int v : mesh_.tetrahedra[t]) share[v] = std::max(share[v], eta2[t] / mean);
    const double excess_share = kGradingExcess * kGradingExcess;
    for (int v = 0; v < mesh_.n_vertices(); ++v) {
      if (share[v] > excess_share) {
        log_g[v] += std::min(power * std::log(share[v] / excess_share), kMaxLogGradingStep);
      } else if (share[v] < 1 && log_g[v] > 0) {
        log_g[v] = std::max(0.0, log_g[v] + std::max(power * std::log(std::max(share[v], 1e-300)),
                                                     -kMaxLogGradingStep));
      }
    }
    return log_g;
  }

  void advance(CycleRecord rec, CycleWork3& w) {
    if (file_.adaptation.estimator_grading) {
      // The next metric's work: counted in the next cycle's mesh_s.
      const auto t = Clock::now();
      previous_log_grading_ = log_grading(w);
      grading_s_ = seconds_since(t);
    }
    report_.cycles.push_back(std::move(rec));
    previous_u_ = std::move(w.u);
    previous_Q_ = std::move(w.Q);
    previous_mesh_ = std::move(mesh_);  // mesh_ is the next cycle's remesh
  }

  const ProblemFile file_;
  const StudyOptions options_;
  const bool writer_, coadapt_;
  // Warm start and balanced stopping: the co-adapted loop's, and the
  // error-only loop's too with the fair baseline.
  const bool solver_practice_;
  const Problem problem_;
  const std::optional<std::array<double, 2>> bounds_;
  const ErrorNorm norm_;
  const int n_;
  int next_ = 0;
  StudyReport report_;
  VolumeMesh mesh_, previous_mesh_;
  double mesh_s_ = 0;
  std::unique_ptr<CoadaptationPolicy> policy_;
  std::vector<double> previous_u_;
  std::vector<Tensor3> previous_Q_;
  // Estimator grading: per vertex of the previous mesh, the log of the
  // factor its metric is raised by (empty: none).
  std::vector<double> previous_log_grading_;
  double grading_s_ = 0;    // its time
  double count_ratio_ = 1;  // delivered / requested vertices, fed forward
  std::optional<double> unit_edge_fraction_, metric_quality_min_;  // of the last remesh
  // Balanced stopping: the previous cycle's estimate in the adaptation norm
  // and its dof count.
  double last_estimate_ = 0;
  int last_n_dofs_ = 0;
};

}  // namespace

std::unique_ptr<LoopRun> make_loop3(const ProblemFile& file, const StudyOptions& options) {
  return std::make_unique<Loop3>(file, options);
}

}  // namespace coadapt::detail
