// The co-adaptation policy, one rule per function (docs/policy.md gives each
// rule's reasons and the measurements behind its constants).
#include "coadapt/adapt/policy.hpp"

#include <algorithm>
#include <cmath>
#include <sstream>

namespace coadapt {

namespace {

// Anisotropy ratio above which K counts as anisotropic for AMG and the
// feed-forward rule, and elements as stretched (the cap's trigger; at or
// below it AMG sees an isotropic operator on the mesh).
constexpr double kAnisotropic = 8;
// Diffusion anisotropy above which M-matrix violations are the mesh's
// doing (an isotropic K on a Delaunay mesh has none to speak of).
constexpr double kNotIsotropic = 1.5;
// BoomerAMG's strength threshold for an anisotropic K (rule 3).
constexpr double kAnisotropicThreshold = 0.5;
// The same on tetrahedra, set from the first cycle: with K anisotropic in
// 3D a high threshold keeps only the strong-direction couplings, a much
// cheaper hierarchy for a few more iterations (docs/policy.md has the
// measurements).
constexpr double kAnisotropicThreshold3 = 0.9;
// An iteration with two smoother sweeps per level, in iterations with one.
constexpr double kSecondSweepCost = 1.6;
// Error guard: the largest growth of the rate-scaled estimate after a
// tightening of the mesh targets.
constexpr double kGuardGrowth = 1.10;
// M-matrix rows: the share that makes the initial mesh aligned at once
// (and an alignment step a whole one), and the share that triggers rule 1.
constexpr double kFeedForwardShare = 0.25;
constexpr double kAlignmentShare = 0.005;
constexpr double kAlignmentStep = 0.5;
// The anisotropy cap is halved, never below this.
constexpr double kMinAnisotropyCap = 4;
// Rule 4's ACVT iterations: doubled from at least this, up to the maximum.
constexpr int kMinAcvtIterations = 5;
constexpr int kMaxAcvtIterations = 40;
// The pricing of shape steps, in AMG-iteration equivalents of work on the
// same mesh: BoomerAMG's set-up, the rest of a cycle (remesh with the
// default ACVT, assembly, estimation), and one more ACVT iteration. The solve
// is about 10 % of a cycle at 17 iterations on the suite's last cycles, and
// an ACVT iteration costs about two AMG iterations (docs/policy.md).
constexpr double kSetupIterations = 5;
constexpr double kOtherWorkIterations = 200;
// The same on tetrahedra, where the remesher makes most of a cycle; the
// rest-of-cycle figure is taken at the low end of what was measured, so
// that the solve's share (and what a shape step may save) is not understated.
constexpr double kSetupIterations3 = 10;
constexpr double kOtherWorkIterations3 = 1500;
constexpr double kAcvtIterationWork = 2;
// Where the operator is isotropic a shape step may not cost accuracy at all
// (beyond the model's own noise).
constexpr double kNoAccuracyLoss = 1.001;
// A standing cap there is relaxed once it costs more than this: looser than
// the step's own bound, so that a cap is not relaxed and retaken on the
// model's cycle-to-cycle noise.
constexpr double kStandingCapLoss = 1.01;

std::string fmt(double x) {
  std::ostringstream o;
  o.precision(3);
  o << x;
  return o.str();
}

bool same_amg(const AmgOptions& a, const AmgOptions& b) {
  return a.strong_threshold == b.strong_threshold && a.aggressive_levels == b.aggressive_levels &&
         a.smoother == b.smoother && a.sweeps == b.sweeps;
}

}  // namespace

CoadaptationPolicy::CoadaptationPolicy(const ProblemFile& file, double diffusion_anisotropy,
                                       int dimension)
    : tolerance_(file.solver.tolerance),
      target_(file.coadaptation.target_iterations),
      file_max_anisotropy_(file.adaptation.max_anisotropy),
      min_quality_(file.coadaptation.min_quality),
      diffusion_anisotropy_(diffusion_anisotropy),
      degree_(file.discretization.degree),
      dimension_(dimension),
      setup_iterations_(dimension == 3 ? kSetupIterations3 : kSetupIterations),
      other_work_iterations_(dimension == 3 ? kOtherWorkIterations3 : kOtherWorkIterations),
      amg_(file.solver.amg) {
  shape_.max_anisotropy = file.adaptation.max_anisotropy;
  shape_.acvt_iterations = file.adaptation.acvt_iterations;
  shape_.alignment = file.coadaptation.initial_alignment;
  guard_order_ = file.adaptation.norm == "H1" ? degree_ : degree_ + 1;
}

PolicyDecision CoadaptationPolicy::update(const SolverObservation& obs) {
  PolicyDecision d;
  PolicyNumbers& n = d.numbers;
  const Judgement j = judge(obs);
  n.iterations = obs.iterations;
  n.convergence_factor = obs.convergence_factor;
  n.target_iterations = target_;
  n.target_convergence_factor = j.rho_target;
  n.positive_offdiagonal_share = j.violation_share;
  n.mesh_anisotropy_max = obs.mesh_anisotropy_max;
  n.metric_quality_min = obs.metric_quality_min;
  n.diffusion_anisotropy = diffusion_anisotropy_;

  Actions actions;
  const bool guard = error_guard(obs, n, actions);
  second_sweep_price(obs, n, actions);
  const bool cap_relaxed = reprice_standing_cap(obs, n, actions);
  n.bound_violations = obs.bound_violations;
  maximum_principle(obs, actions);
  const bool aligned_ahead = feed_forward_alignment(obs, j, n, actions);
  // On tetrahedra an anisotropic K gets its strength threshold on the first
  // cycle: it costs no accuracy, and the saving is measured, not predicted.
  if (j.first && dimension_ == 3 && diffusion_anisotropy_ > kAnisotropic &&
      amg_.strong_threshold < anisotropic_threshold())
    raise_threshold(actions);
  // Whichever rule switched it on: a balanced stop's count with aggressive
  // coarsening is judged on the iterations done.
  const bool setup_rule_on = obs.balanced && amg_.aggressive_levels > 0 && j.amg_sees_isotropic;
  n.iterations_done = j.done;
  std::string verdict;
  if (setup_rule_on)
    verdict = balanced_setup_judgement(obs, j, n, actions);
  else if (j.slow)
    verdict = tighten(obs, j, guard || cap_relaxed, aligned_ahead, n, actions);
  else if (j.fast)
    verdict = relax(obs, guard, actions);
  else
    verdict = "on target (" + std::to_string(obs.iterations) + " its, rho " +
              fmt(obs.convergence_factor) + ")";
  balanced_setup_switch_on(obs, j, setup_rule_on, actions);
  last_done_ = j.done;

  d.text = verdict + (actions.empty() ? ": keep" : ": ");
  for (std::size_t i = 0; i < actions.size(); ++i) d.text += (i ? "; " : "") + actions[i];
  n.a_max = shape_.max_anisotropy;
  n.alignment = shape_.alignment;
  n.k_delaunay = shape_.k_delaunay ? 1 : 0;
  n.acvt_iterations = shape_.acvt_iterations;
  n.amg_strong_threshold = amg_.strong_threshold;
  n.amg_aggressive_levels = amg_.aggressive_levels;
  n.amg_sweeps = amg_.sweeps;
  return d;
}

CoadaptationPolicy::Judgement CoadaptationPolicy::judge(const SolverObservation& obs) {
  Judgement j;
  j.rho_target = std::pow(tolerance_, 1.0 / target_);
  j.violation_share =
      obs.n_rows > 0 ? static_cast<double>(obs.positive_offdiagonal_rows) / obs.n_rows : 0.0;
  j.amg_sees_isotropic =
      shape_.k_delaunay || shape_.alignment >= 1 || obs.mesh_anisotropy_max <= kAnisotropic;
  j.first = last_iterations_ < 0;
  // The trend counts only when the AMG settings did not change in between.
  const bool trend = last_iterations_ >= 0 && last_amg_ && same_amg(*last_amg_, amg_) &&
                     obs.iterations + (obs.iterations - last_iterations_) > target_;
  j.over = !obs.converged || obs.iterations > target_ || obs.convergence_factor > j.rho_target;
  j.slow = j.over || trend;
  j.fast = obs.converged && obs.iterations <= target_ / 2 &&
           obs.convergence_factor <= j.rho_target * j.rho_target;
  j.done = obs.balanced ? obs.iterations_done : obs.iterations;
  last_amg_ = amg_;
  last_iterations_ = obs.iterations;
  return j;
}

// Error guard: the estimates scaled by the optimal rate, η N^{r/2}, must not
// grow by more than kGuardGrowth after a tightening of the mesh targets;
// every estimate given counts, the largest growth decides. Returns whether
// it fired.
bool CoadaptationPolicy::error_guard(const SolverObservation& obs, PolicyNumbers& n,
                                     Actions& actions) {
  const auto scale = [&](const std::optional<double>& eta) -> std::optional<double> {
    if (!eta || obs.n_dofs <= 0) return std::nullopt;
    return *eta * std::pow(obs.n_dofs, static_cast<double>(guard_order_) / dimension_);
  };
  const std::optional<double> scaled = scale(obs.estimate),
                              scaled_zz = scale(obs.estimate_zz_energy),
                              scaled_interp = scale(obs.estimate_interpolation_l2);
  double growth = 0;
  if (last_tightened_mesh_) {
    if (scaled && last_scaled_estimate_) {
      double g = *scaled / *last_scaled_estimate_;
      n.scaled_estimate_ratio = g;
      // L2: only a growth both L2 estimates show (see SolverObservation).
      if (scaled_interp && last_scaled_interpolation_) {
        const double gi = *scaled_interp / *last_scaled_interpolation_;
        n.scaled_interpolation_ratio = gi;
        g = std::min(g, gi);
      }
      growth = std::max(growth, g);
    }
    if (scaled_zz && last_scaled_zz_energy_) {
      n.scaled_zz_energy_ratio = *scaled_zz / *last_scaled_zz_energy_;
      growth = std::max(growth, *scaled_zz / *last_scaled_zz_energy_);
    }
  }
  if (scaled) last_scaled_estimate_ = scaled;
  if (scaled_zz) last_scaled_zz_energy_ = scaled_zz;
  if (scaled_interp) last_scaled_interpolation_ = scaled_interp;
  const bool guard = growth > kGuardGrowth;
  if (guard && last_alignment_step_ > 0) {
    shape_.alignment = std::max(0.0, shape_.alignment - last_alignment_step_);
    alignment_rejected_ = true;
    actions.push_back("error guard (eta N^{r/2} grew " + fmt(growth) + "x): alignment back to " +
                      fmt(shape_.alignment) + " (not raised again)");
  }
  if (guard && last_anisotropy_step_ < 1) {
    // Half the step back (geometrically): all of it would give back the
    // iterations the step removed.
    shape_.max_anisotropy =
        std::min(file_max_anisotropy_, shape_.max_anisotropy / std::sqrt(last_anisotropy_step_));
    anisotropy_floor_ = std::max(anisotropy_floor_, shape_.max_anisotropy);
    actions.push_back("error guard: a_max back to " + fmt(shape_.max_anisotropy) +
                      " (not below again)");
  }
  last_tightened_mesh_ = false;
  last_alignment_step_ = 0;
  last_anisotropy_step_ = 1;
  return guard;
}

// The standing anisotropy cap, priced again on every cycle's error model: a
// solution's anisotropy grows as the meshes resolve it (line singularities,
// layers), so a cap that was free when it was taken can cost accuracy later.
// Where the operator is isotropic (co-adaptation may only tune the solver
// there) a cap that would now cost more than kStandingCapLoss is doubled
// until it does not (up to the file's), and not tightened below that again.
// Returns whether it relaxed the cap.
bool CoadaptationPolicy::reprice_standing_cap(const SolverObservation& obs, PolicyNumbers& n,
                                              Actions& actions) {
  if (!obs.cap_error_ratio || diffusion_anisotropy_ > kNotIsotropic ||
      shape_.max_anisotropy >= file_max_anisotropy_)
    return false;
  // cap_error_ratio(a) is the error with cap a over the error with the
  // current one: the current cap's cost is 1 / cap_error_ratio(file's).
  const double uncapped = obs.cap_error_ratio(file_max_anisotropy_);
  if (!(uncapped > 0)) return false;
  const double cost = 1 / uncapped;
  n.standing_cap_error_ratio = cost;
  if (!(cost > kStandingCapLoss)) return false;
  const double before = shape_.max_anisotropy;
  double a = before;
  while (a < file_max_anisotropy_ && obs.cap_error_ratio(a) / uncapped > kStandingCapLoss)
    a = std::min(file_max_anisotropy_, 2 * a);
  shape_.max_anisotropy = a;
  anisotropy_floor_ = std::max(anisotropy_floor_, a);
  last_anisotropy_step_ = 1;
  actions.push_back("standing cap a_max " + fmt(before) + " now costs x" + fmt(cost) +
                    " in error (isotropic operator): a_max -> " + fmt(a) + " (not below again)");
  return true;
}

// Rule 3's second smoother sweep, judged by its price on the first cycle
// that used it (whatever else changed with it: a sweep that only shares the
// credit is not worth its cost either).
void CoadaptationPolicy::second_sweep_price(const SolverObservation& obs, PolicyNumbers& n,
                                            Actions& actions) {
  if (sweeps_raised_at_ < 0) return;
  const double priced = kSecondSweepCost * obs.iterations;
  n.second_sweep_priced_iterations = priced;
  n.second_sweep_iterations_before = sweeps_raised_at_;
  if (amg_.sweeps == 2 && (!obs.converged || priced >= sweeps_raised_at_)) {
    amg_.sweeps = 1;
    sweeps_failed_ = true;
    actions.push_back("second smoother sweep did not pay (" + std::to_string(obs.iterations) +
                      " its x " + fmt(kSecondSweepCost) +
                      " >= " + std::to_string(sweeps_raised_at_) +
                      " before): AMG smoother sweeps 2 -> 1 (not again in this run)");
  }
  sweeps_raised_at_ = -1;
}

// u_h outside the solution bounds: K-Delaunay connectivity for the rest of
// the run (vertices from the error metric, Delaunay in K⁻¹).
void CoadaptationPolicy::maximum_principle(const SolverObservation& obs, Actions& actions) {
  if (obs.bound_violations <= 0 || diffusion_anisotropy_ <= kNotIsotropic || shape_.k_delaunay ||
      dimension_ == 3)
    return;
  shape_.k_delaunay = true;
  shape_.alignment = 0;
  actions.push_back(
      "maximum principle violated at " + std::to_string(obs.bound_violations) +
      " vertices: K-Delaunay connectivity (vertices from the error metric, Delaunay in K^-1)");
}

// Feed-forward on the initial mesh: an anisotropic operator that its mesh
// leaves unaligned makes AMG slower with every refinement; align from the
// first adapted mesh instead of waiting for the iterations to show it.
// Undone by the error guard like any alignment step.
bool CoadaptationPolicy::feed_forward_alignment(const SolverObservation& obs, const Judgement& j,
                                                PolicyNumbers& n, Actions& actions) {
  if (!(j.first && !shape_.k_delaunay && !alignment_rejected_ &&
        j.violation_share > kFeedForwardShare && diffusion_anisotropy_ > kAnisotropic &&
        shape_.alignment < 1))
    return false;
  // On tetrahedra the solve is a few per cent of a cycle: an alignment
  // that costs accuracy rarely pays there, so it is priced first.
  if (dimension_ == 3 && obs.alignment_error_ratio &&
      !priced_step_pays(price(obs.alignment_error_ratio(1), obs.iterations),
                        "feed-forward alignment", n, actions))
    return false;
  const double before = shape_.alignment;
  shape_.alignment = 1;
  last_alignment_step_ = 1 - before;
  last_tightened_mesh_ = true;
  actions.push_back("M-matrix violations in " + fmt(100 * j.violation_share) +
                    " % of rows, diffusion anisotropy " + fmt(diffusion_anisotropy_) +
                    ": K^-1 alignment " + fmt(before) + " -> 1 before the iterations grow");
  if (amg_.strong_threshold < anisotropic_threshold()) raise_threshold(actions);
  return true;
}

double CoadaptationPolicy::anisotropic_threshold() const {
  return dimension_ == 3 ? kAnisotropicThreshold3 : kAnisotropicThreshold;
}

void CoadaptationPolicy::raise_threshold(Actions& actions) {
  actions.push_back("anisotropic operator: AMG strong threshold " + fmt(amg_.strong_threshold) +
                    " -> " + fmt(anisotropic_threshold()));
  amg_.strong_threshold = anisotropic_threshold();
}

// Rule 5, judging: with aggressive coarsening on and a balanced stop, the
// count is its doing: judged on the iterations done against L = 4T/3 and
// their trend; over it, aggressive coarsening goes off for the run.
std::string CoadaptationPolicy::balanced_setup_judgement(const SolverObservation& obs,
                                                         const Judgement& j, PolicyNumbers& n,
                                                         Actions& actions) {
  const int limit = std::max(target_, 4 * target_ / 3);
  n.aggressive_iteration_limit = limit;
  const bool growing = last_done_ >= 0 && j.done + (j.done - last_done_) > limit;
  if (obs.converged && j.done <= limit && !growing)
    return "on target with aggressive coarsening (" + std::to_string(j.done) +
           " its done <= " + std::to_string(limit) + ")";
  amg_.aggressive_levels = 0;
  aggressive_failed_ = true;
  actions.push_back("AMG aggressive coarsening off (not again in this run)");
  return "slow with aggressive coarsening (" + std::to_string(j.done) + " its done" +
         (j.done > limit ? " > " : ", growing; limit ") + std::to_string(limit) + ")";
}

// Slow cycle: rules 1–4, each step once per cycle.
std::string CoadaptationPolicy::tighten(const SolverObservation& obs, const Judgement& j,
                                        bool guard, bool aligned_ahead, PolicyNumbers& n,
                                        Actions& actions) {
  const std::string verdict =
      !obs.converged ? "not converged"
      : j.over
          ? "slow (" + std::to_string(obs.iterations) + " its, rho " + fmt(obs.convergence_factor) +
                " vs target " + std::to_string(target_) + " its, rho " + fmt(j.rho_target) + ")"
          : "slow trend (" + std::to_string(obs.iterations) + " its, growing; target " +
                std::to_string(target_) + ")";
  bool mesh_step = false;
  if (!aligned_ahead && !guard) {
    mesh_step = tighten_alignment(obs, j, n, actions);
    // With aggressive coarsening on, a slow count is first its doing: it
    // goes off below (rule 3), and the cap waits for a slow cycle without
    // it, so that the mesh does not pay for what the hierarchy caused.
    if (!mesh_step && j.over && amg_.aggressive_levels == 0)
      mesh_step = tighten_anisotropy_cap(obs, n, actions);
  }
  last_tightened_mesh_ = mesh_step || aligned_ahead;
  tighten_amg(obs, j, actions);
  if (j.over) tighten_quality(obs, n, actions);
  return verdict;
}

// Rule 1, M-matrix: K⁻¹ alignment up by a step (a whole one above the
// feed-forward share) while the stiffness matrix has positive off-diagonals.
bool CoadaptationPolicy::tighten_alignment(const SolverObservation& obs, const Judgement& j,
                                           PolicyNumbers& n, Actions& actions) {
  if (alignment_rejected_ || shape_.k_delaunay || j.violation_share <= kAlignmentShare ||
      diffusion_anisotropy_ <= kNotIsotropic || shape_.alignment >= 1)
    return false;
  const double before = shape_.alignment;
  const double next =
      std::min(1.0, before + (j.violation_share > kFeedForwardShare ? 1.0 : kAlignmentStep));
  if (obs.alignment_error_ratio &&
      !priced_step_pays(price(obs.alignment_error_ratio(next), obs.iterations), "alignment", n,
                        actions))
    return false;
  shape_.alignment = next;
  last_alignment_step_ = shape_.alignment - before;
  actions.push_back("M-matrix violations in " + fmt(100 * j.violation_share) +
                    " % of rows: K^-1 alignment " + fmt(before) + " -> " + fmt(shape_.alignment));
  return true;
}

// Rule 2, anisotropy cap: halved while the elements are stretched, not below
// kMinAnisotropyCap nor below what the error guard restored.
bool CoadaptationPolicy::tighten_anisotropy_cap(const SolverObservation& obs, PolicyNumbers& n,
                                                Actions& actions) {
  const double tightened =
      std::max(kMinAnisotropyCap, std::min(shape_.max_anisotropy, obs.mesh_anisotropy_max) / 2);
  if (!(obs.mesh_anisotropy_max > kAnisotropic && shape_.max_anisotropy > kMinAnisotropyCap &&
        tightened >= anisotropy_floor_))
    return false;
  if (obs.cap_error_ratio &&
      !priced_step_pays(price(obs.cap_error_ratio(tightened), obs.iterations), "anisotropy cap", n,
                        actions))
    return false;
  const double before = shape_.max_anisotropy;
  shape_.max_anisotropy = tightened;
  last_anisotropy_step_ = shape_.max_anisotropy / before;
  actions.push_back("element anisotropy " + fmt(obs.mesh_anisotropy_max) + ": a_max " +
                    fmt(before) + " -> " + fmt(shape_.max_anisotropy));
  return true;
}

ShapePrice CoadaptationPolicy::price(double error_ratio, int iterations) const {
  ShapePrice p;
  p.error_ratio = error_ratio;
  const double its = std::max(1, iterations);
  const double after = std::min<double>(its, target_);
  p.solve_ratio = (setup_iterations_ + after) / (setup_iterations_ + its);
  p.solve_share = (setup_iterations_ + its) / (other_work_iterations_ + setup_iterations_ + its);
  p.rate_order = guard_order_;
  p.dimension = dimension_;
  return p;
}

ShapePrice CoadaptationPolicy::price_acvt(int iterations, int acvt_before, int acvt_after) const {
  ShapePrice p = price(1.0, iterations);  // better elements cost no accuracy
  const double its = std::max(1, iterations);
  p.added_work_share = kAcvtIterationWork * (acvt_after - acvt_before) /
                       (other_work_iterations_ + setup_iterations_ + its);
  return p;
}

bool CoadaptationPolicy::priced_step_pays(const ShapePrice& p, const char* what, PolicyNumbers& n,
                                          Actions& actions) const {
  n.shape_error_ratio = p.error_ratio;
  n.shape_solve_ratio = p.solve_ratio;
  n.shape_solve_share = p.solve_share;
  n.shape_equal_error_time_ratio = p.equal_error_time_ratio();
  const bool isotropic = diffusion_anisotropy_ <= kNotIsotropic;
  if (p.pays() && !(isotropic && p.error_ratio > kNoAccuracyLoss)) return true;
  actions.push_back(std::string(what) + " step refused: predicted error x" + fmt(p.error_ratio) +
                    ", solve x" + fmt(p.solve_ratio) + " (share " + fmt(p.solve_share) +
                    "), total time at equal error x" + fmt(p.equal_error_time_ratio()) +
                    (isotropic && p.error_ratio > kNoAccuracyLoss
                         ? " (isotropic operator: no accuracy traded)"
                         : ""));
  return false;
}

// Rule 3, one AMG step: aggressive coarsening off; else the anisotropic
// strength threshold; else (over the target) a second smoother sweep.
void CoadaptationPolicy::tighten_amg(const SolverObservation& obs, const Judgement& j,
                                     Actions& actions) {
  if (amg_.aggressive_levels > 0) {
    amg_.aggressive_levels = 0;
    // Not again in this run once it was over the target (a trend alone is a
    // forecast: a later fast cycle may try it again).
    aggressive_failed_ = aggressive_failed_ || j.over;
    actions.push_back("AMG aggressive coarsening off");
  } else if (diffusion_anisotropy_ > kAnisotropic &&
             amg_.strong_threshold < anisotropic_threshold()) {
    raise_threshold(actions);
  } else if (j.over && amg_.sweeps < 2 && !sweeps_failed_) {
    amg_.sweeps = 2;
    sweeps_raised_at_ = obs.iterations;
    actions.push_back("AMG smoother sweeps 1 -> 2");
  }
}

// Rule 4, minimum quality: more ACVT iterations while the metric quality
// minimum is below Co-adaptation/min quality.
void CoadaptationPolicy::tighten_quality(const SolverObservation& obs, PolicyNumbers& n,
                                         Actions& actions) {
  if (dimension_ == 3 ||
      !(obs.metric_quality_min < min_quality_ && shape_.acvt_iterations < kMaxAcvtIterations))
    return;
  const int before = shape_.acvt_iterations;
  const int after = std::min(kMaxAcvtIterations, std::max(kMinAcvtIterations, 2 * before));
  if (!priced_step_pays(price_acvt(obs.iterations, before, after), "ACVT iterations", n, actions))
    return;
  shape_.acvt_iterations = after;
  actions.push_back("quality min " + fmt(obs.metric_quality_min) + " < " + fmt(min_quality_) +
                    ": ACVT iterations " + std::to_string(before) + " -> " +
                    std::to_string(shape_.acvt_iterations));
}

// Fast cycle: cheaper meshes and hierarchies. The alignment weight is not
// relaxed: it is what keeps the M-matrix.
std::string CoadaptationPolicy::relax(const SolverObservation& obs, bool guard, Actions& actions) {
  if (!guard && shape_.max_anisotropy < file_max_anisotropy_) {
    const double before = shape_.max_anisotropy;
    shape_.max_anisotropy = std::min(file_max_anisotropy_, 2 * before);
    actions.push_back("a_max " + fmt(before) + " -> " + fmt(shape_.max_anisotropy));
  }
  if (amg_.aggressive_levels == 0 && !aggressive_failed_ && amg_.sweeps == 1) {
    amg_.aggressive_levels = 1;
    actions.push_back("AMG aggressive coarsening on 1 level (cheaper set-up)");
  }
  return "fast (" + std::to_string(obs.iterations) + " its, rho " + fmt(obs.convergence_factor) +
         ")";
}

// Rule 5, switching on: a balanced stop after at most L/2 iterations, where
// the operator looks isotropic to AMG, makes the set-up most of the solve:
// one level of aggressive coarsening halves it.
void CoadaptationPolicy::balanced_setup_switch_on(const SolverObservation& obs, const Judgement& j,
                                                  bool setup_rule_on, Actions& actions) {
  const int limit = std::max(target_, 4 * target_ / 3);
  if (setup_rule_on || j.slow || !obs.balanced || aggressive_failed_ ||
      amg_.aggressive_levels != 0 || amg_.sweeps != 1 || !j.amg_sees_isotropic ||
      2 * j.done > limit)
    return;
  amg_.aggressive_levels = 1;
  actions.push_back("balanced stop after " + std::to_string(obs.iterations_done) +
                    " its: AMG aggressive coarsening on 1 level (halves the set-up)");
}

}  // namespace coadapt
