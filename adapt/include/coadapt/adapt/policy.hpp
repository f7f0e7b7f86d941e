#pragma once
/// \file policy.hpp
/// The co-adaptation policy: what the linear solver measured on cycle k
/// sets the element-shape targets of the metric for cycle k + 1 and the
/// BoomerAMG parameters of its solve.
///
/// A cycle is *slow* when AMG needed more than T iterations
/// (`Co-adaptation/target iterations`), its factor exceeded ρ* = tol^{1/T},
/// it did not converge, or the growth of the count, continued one cycle,
/// would exceed T; *fast* at ≤ T/2 iterations and ρ ≤ ρ*². The rules, each
/// one member function below, in the order `update` applies them:
/// - error guard: a tightening that made the rate-scaled error estimate grow
///   by more than 10 % is undone;
/// - second sweep: a second AMG smoother sweep that does not pay its price
///   is dropped;
/// - standing cap: where the operator is isotropic, an anisotropy cap taken
///   earlier is priced again on this cycle's error model and relaxed when it
///   now costs accuracy;
/// - maximum principle: u_h outside the solution bounds switches to
///   K-Delaunay connectivity;
/// - feed-forward: an unaligned anisotropic operator on the initial mesh is
///   aligned at once;
/// - slow cycle: M-matrix alignment, anisotropy cap, one AMG step, ACVT
///   iterations (rules 1–4); the alignment, the cap and the ACVT iterations
///   change the elements and are priced first (`price`, `price_acvt`): taken
///   only when the predicted total time at equal error falls, and where the
///   operator is isotropic never at a predicted loss of accuracy;
/// - fast cycle: relax the cap, cheaper AMG set-up;
/// - balanced stop (rule 5): aggressive coarsening after short balanced solves.
/// docs/policy.md gives each rule with its reasons and measurements. The
/// decisions use counts only, never times (determinism).

#include <functional>
#include <optional>
#include <string>
#include <vector>

#include "coadapt/adapt/diagnostics.hpp"
#include "coadapt/adapt/error_metric.hpp"
#include "coadapt/solver/linear_solver.hpp"
#include "coadapt/solver/parameters.hpp"

namespace coadapt {

/// What one cycle measured.
struct SolverObservation {
  int iterations = 0;
  double convergence_factor = 0;
  bool converged = true;
  int n_rows = 0;
  int positive_offdiagonal_rows = 0;  ///< rows with a positive off-diagonal entry
  int bound_violations = 0;           ///< vertices where u_h leaves Problem/solution bounds
  double mesh_anisotropy_max = 1;     ///< largest element anisotropy (Euclidean)
  double metric_quality_min = 1;      ///< smallest element quality in the metric (1 when unknown)
  /// The error estimate η in the norm of the metric (L2: residual L2; H1: residual).
  std::optional<double> estimate;
  /// H1 norm: also the energy-norm ZZ estimate. The residual overestimates
  /// the energy error of unaligned anisotropic meshes, ZZ misses the
  /// oscillations of a solution that breaks the maximum principle: the
  /// guard watches both.
  std::optional<double> estimate_zz_energy;
  /// L2 (and Linf) norm: also the interpolation estimate ‖u − Π_h u‖ from the
  /// recovered Hessian. The guard counts a growth only when both L2
  /// estimates show it: the residual L2 estimate's effectivity depends on the
  /// element shape, the interpolation estimate's much less.
  std::optional<double> estimate_interpolation_l2;
  int n_dofs = 0;
  /// The solve ended on the balanced stop: `iterations` and
  /// `convergence_factor` are then extrapolated to Solver/tolerance, and
  /// `iterations_done` is what it took.
  bool balanced = false;
  int iterations_done = 0;
  /// The continuous model's error of the next metric with a shape step
  /// over its error without, at equal complexity (`model_error_at_equal_complexity`):
  /// for an anisotropy cap a (against the current one), and for an
  /// alignment weight w (against the current one). Unset: the step is
  /// taken unpriced (rule tests that do not model the error).
  std::function<double(double a_cap)> cap_error_ratio;
  std::function<double(double alignment)> alignment_error_ratio;
};

/// Element-shape targets for the next metric.
struct ShapeTargets {
  double max_anisotropy = 1e4;  ///< a_max: cap of the metric's size ratio
  double alignment = 0;         ///< w ∈ [0, 1]: weight of the K⁻¹ alignment
  bool k_delaunay = false;  ///< K⁻¹-Delaunay connectivity (M-matrix, maximum principle); w unused
  int acvt_iterations = AcvtOptions{}.iterations;  ///< ACVT iterations of the remesher
};

struct PolicyDecision {
  std::string text;       ///< e.g. "slow (23 its > 15): alignment 0 -> 0.5; ..."
  PolicyNumbers numbers;  ///< the measured and the new values
};

class CoadaptationPolicy {
 public:
  /// \param diffusion_anisotropy the largest eigenvalue ratio of K over the domain (1: isotropic).
  /// \param dimension 2 or 3. On tetrahedra there is no K-Delaunay
  /// connectivity and no ACVT (the maximum-principle and quality rules do
  /// not act), the rest of a cycle outweighs the solve far more (the
  /// prices), the error goes like N^{−r/3}, and the feed-forward alignment
  /// is priced like any other shape step.
  CoadaptationPolicy(const ProblemFile& file, double diffusion_anisotropy, int dimension = 2);

  const ShapeTargets& shape() const { return shape_; }
  const AmgOptions& amg() const { return amg_; }

  /// Updates the targets after a cycle and says why.
  PolicyDecision update(const SolverObservation& obs);

 private:
  /// How a cycle compares with the targets (computed before any rule acts).
  struct Judgement {
    double rho_target = 0, violation_share = 0;
    bool first = false;  ///< the initial mesh's solve
    bool over = false;   ///< over the iteration or factor target, or not converged
    bool slow = false;   ///< over, or growing past the target by the trend
    bool fast = false;
    bool amg_sees_isotropic = false;  ///< the operator looks isotropic to AMG in the mesh's frame
    int done = 0;                     ///< the iterations the solve did
  };
  using Actions = std::vector<std::string>;

  Judgement judge(const SolverObservation& obs);
  bool error_guard(const SolverObservation& obs, PolicyNumbers& n, Actions& actions);
  void second_sweep_price(const SolverObservation& obs, PolicyNumbers& n, Actions& actions);
  bool reprice_standing_cap(const SolverObservation& obs, PolicyNumbers& n, Actions& actions);
  void maximum_principle(const SolverObservation& obs, Actions& actions);
  bool feed_forward_alignment(const SolverObservation& obs, const Judgement& j, PolicyNumbers& n,
                              Actions& actions);
  std::string balanced_setup_judgement(const SolverObservation& obs, const Judgement& j,
                                       PolicyNumbers& n, Actions& actions);
  std::string tighten(const SolverObservation& obs, const Judgement& j, bool guard,
                      bool aligned_ahead, PolicyNumbers& n, Actions& actions);
  bool tighten_alignment(const SolverObservation& obs, const Judgement& j, PolicyNumbers& n,
                         Actions& actions);
  bool tighten_anisotropy_cap(const SolverObservation& obs, PolicyNumbers& n, Actions& actions);
  void tighten_amg(const SolverObservation& obs, const Judgement& j, Actions& actions);
  void tighten_quality(const SolverObservation& obs, PolicyNumbers& n, Actions& actions);
  std::string relax(const SolverObservation& obs, bool guard, Actions& actions);
  void balanced_setup_switch_on(const SolverObservation& obs, const Judgement& j,
                                bool setup_rule_on, Actions& actions);
  void raise_threshold(Actions& actions);
  /// BoomerAMG's strength threshold for an anisotropic K (rule 3): 0.5 on
  /// triangles, 0.9 on tetrahedra.
  double anisotropic_threshold() const;
  /// The price of a shape step with predicted error ratio `error_ratio`
  /// (at equal N) after a cycle of `iterations`: the step is assumed to bring
  /// the count to the target at best (the solve's saving), the set-up and
  /// the rest of the cycle's work counted in iteration equivalents.
  ShapePrice price(double error_ratio, int iterations) const;
  /// The price of raising the ACVT iterations from `acvt_before` to
  /// `acvt_after`: no error cost, the same saving, the remesher's added work.
  ShapePrice price_acvt(int iterations, int acvt_before, int acvt_after) const;
  /// Whether a priced step is taken (recorded in `n`, explained in `actions` when not).
  bool priced_step_pays(const ShapePrice& p, const char* what, PolicyNumbers& n,
                        Actions& actions) const;

  double tolerance_;
  int target_;
  double file_max_anisotropy_, min_quality_, diffusion_anisotropy_;
  int degree_;
  int dimension_ = 2;
  double setup_iterations_, other_work_iterations_;
  ShapeTargets shape_;
  AmgOptions amg_;
  std::optional<double> last_scaled_estimate_, last_scaled_zz_energy_, last_scaled_interpolation_;
  bool last_tightened_mesh_ = false;
  int guard_order_ = 1;  ///< rate exponent r of the guard: η N^{r/2}
  int last_iterations_ = -1;
  std::optional<AmgOptions> last_amg_;
  bool aggressive_failed_ = false;
  int last_done_ = -1;  ///< the iterations the last solve did
  /// The error guard took an alignment step back: not again in this run
  /// (retrying it flips between aligned and unaligned meshes every cycle).
  bool alignment_rejected_ = false;
  /// Likewise the anisotropy cap: no tightening below the value the error
  /// guard restored.
  double anisotropy_floor_ = 0;
  double last_alignment_step_ = 0, last_anisotropy_step_ = 1;
  /// The count (to tolerance) of the cycle that raised the smoother sweeps
  /// to two, until the next cycle judges the step (-1: none pending).
  int sweeps_raised_at_ = -1;
  bool sweeps_failed_ = false;  ///< the second sweep did not pay: not again
};

}  // namespace coadapt
