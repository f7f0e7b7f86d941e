#pragma once
/// \file coadaptation.hpp
/// The solver-feedback policy: what the linear solver measured on cycle k
/// sets the element-shape targets of the metric for cycle k + 1 and the
/// BoomerAMG parameters of its solve.
///
/// ## The policy (every decision is logged with the numbers behind it)
///
/// Targets: the iteration count T (`Co-adaptation/target iterations`) and
/// the convergence factor ρ* = tol^{1/T} it implies (T = 15, tol = 1e-10:
/// ρ* = 0.215). A cycle is
/// - *slow* when AMG needed more than T iterations, ρ > ρ*, or did not converge,
///   or when the iteration count's growth from the previous cycle, continued
///   one cycle, would exceed T with unchanged AMG settings (the trend: AMG
///   counts on adapted meshes grow with the size, and the next mesh is twice
///   as large) — a trend alone triggers only step 1 and the AMG step;
/// - *fast* when it needed at most T/2 iterations and ρ ≤ ρ*².
///
/// Initial mesh — feed-forward: when more than a quarter of the stiffness
/// rows of cycle 0 have positive off-diagonal entries and K is anisotropic
/// (ratio > 8), set w = 1 and the strong threshold to 0.5 at once, slow or
/// not: an operator its mesh leaves unaligned makes AMG slower with every
/// refinement (smooth-aniso, error-only: 13 → 36 iterations over 7 cycles),
/// and waiting for the iterations to show it costs the cycles until then
/// (smooth-aniso used to align at cycle 3; its H¹ error jumped 2.8× there
/// and the rates over the adapted cycles were −0.75 / −0.12, now −1.0 /
/// −0.5 with 8–14 iterations on every cycle). The error guard undoes it like
/// any alignment step.
///
/// Slow cycle — tighten, in this order, each step once per cycle:
/// 1. M-matrix: when more than 0.5 % of the stiffness rows have positive
///    off-diagonal entries and K is anisotropic, raise the K⁻¹ alignment
///    weight w by 0.5 (to 1). The metric is intersected with the K⁻¹ shape
///    (`intersect_diffusion_alignment`): elements equilateral in K⁻¹ make the
///    P1 matrix an M-matrix (discrete maximum principle) and the operator
///    look isotropic to AMG.
///    When u_h leaves `Problem/solution bounds` (the maximum principle is
///    violated) on any cycle, slow or not, switch to K-Delaunay connectivity
///    for the rest of the run: the vertices follow the error metric alone
///    (w = 0), the remeshed mesh is reconnected Delaunay in K⁻¹
///    (`delaunay_reconnect`), so every interior stiffness entry is ≤ 0.
///    (Measured on dmp-aniso at 32k vertices against the exact K⁻¹ shape
///    c·S ⊇ M used before: ZZ estimate 0.64 vs 0.97, error-only 0.57; AMG
///    iterations 13 either way.)
/// 2. Anisotropy cap: when the mesh's element anisotropy exceeds 8 and step 1
///    did not apply, halve a_max (not below 4).
/// 3. AMG, one step: aggressive coarsening off (and never on again in the
///    run when the iterations were over the target, not a mere trend); else,
///    for an anisotropic K (ratio > 8), strong threshold 0.25 → 0.5; else
///    (iterations over the target, not a mere trend) two smoother sweeps
///    instead of one. Measured: on unaligned (error-only) meshes of the four
///    anisotropic suite problems 0.5 takes ≈ 20 % more iterations than 0.25
///    at equal solve time (sparser coarse levels, cheaper set-up and
///    V-cycles); on smooth-aniso's aligned co-adapted meshes it cuts the
///    cumulative solve time by 7 % (solve cut 1.69× vs 1.58×, three runs
///    each); for an isotropic K on an anisotropic mesh (internal-layer) it
///    raised the maximum to 21 iterations and the solve time (cut 1.22× vs
///    1.34× without it), so the step is for anisotropic K only. Thresholds 0.7–0.9 take more iterations still (0.7–0.85 with
///    l1-Gauss–Seidel doubled them on unaligned smooth-aniso meshes); HMIS,
///    PMIS, Falgout and classical interpolation differ by ±10 %.
///    The second sweep is judged on the next cycle by its price: an
///    iteration with two sweeps of hybrid symmetric Gauss–Seidel costs
///    ≈ 1.6 of one (measured on internal-layer's error-only meshes, 4k–32k
///    vertices: 1.06–1.72× per iteration, for only 8–10 % fewer
///    iterations: pointwise smoothing does little for stretched elements).
///    When 1.6 × its iterations reach the count before it, it goes back to
///    one sweep for the rest of the run (internal-layer: 20 → 13 iterations
///    at twice the price per iteration, a solve cut of 0.99 in suite30).
/// 4. Minimum quality: when the mesh's metric quality minimum is below
///    `Co-adaptation/min quality`, double the ACVT iterations (to 40).
///
/// Balanced stop — set-up (rule 5): when a solve ended on the balanced stop
/// after at most L/2 iterations (L = 4T/3, 20 for T = 15), on a cycle that
/// is not slow, switch on one level of aggressive coarsening: the stop
/// needs few iterations, so BoomerAMG's set-up is most of the solve, and
/// aggressive coarsening halves it (smooth-aniso's final co-adapted mesh,
/// zero initial guess, best of 7: set-up 0.048 → 0.023 s, an iteration
/// 5.3 → 2.3 ms, 17 → 35 iterations to 1e-10, so the iterations to a given
/// error cost about the same). While it is on (by this rule or by the fast
/// rule below) and the solves end on the balanced stop, the counts are its doing:
/// the cycle is judged on the iterations done against L alone (no mesh
/// step, no other AMG step); over L, or growing past L by the trend of
/// rule 3, it goes off for the rest of the run. All of this only where the
/// operator looks isotropic to AMG in the observed mesh's frame (K⁻¹-aligned
/// or K-Delaunay elements, or element anisotropy ≤ 8); elsewhere the cycle
/// is judged as before (internal-layer's stretched elements under an
/// isotropic K took 6 → 29 iterations with it, and judged on the iterations
/// done its anisotropy cap was never tightened).
/// The decisions use counts only, never times (determinism).
///
/// Fast cycle — relax (cheaper meshes and hierarchies): double a_max (up to
/// `Adaptation/max anisotropy`); one level of aggressive coarsening (cheaper
/// AMG set-up, about twice the iterations) unless it failed before (over
/// the target) or two sweeps are in use.
/// The alignment weight is not relaxed: it is what keeps the M-matrix.
///
/// Error guard: the residual estimate in the adaptation norm (L2: h_min-
/// weighted, H1/energy: Kunert's; reliable where the interpolation model and
/// ZZ miss the pollution of unaligned anisotropic diffusion) and, for H1,
/// also the energy-norm ZZ estimate (the residual overestimates the energy
/// error of unaligned meshes: smooth-aniso's error-only meshes 4×, its
/// aligned ones 0.95×, so alone it welcomed an alignment that doubled the
/// energy error), each scaled by the optimal rate (η N^{r/2}, r = p + 1 for
/// L2, p for H1), must not grow by more than 10 % from one cycle to the next after a
/// tightening of the mesh targets; when it does, that tightening is undone
/// (a_max doubled, w lowered by 0.5) and the decision says so.
///
/// Solver side also: with `Co-adaptation/warm start` the solve starts from the
/// previous cycle's solution interpolated on the new mesh (nested iteration),
/// and with `Co-adaptation/stopping share` s > 0 (balanced stopping, in the
/// loop: adaptive_loop.cpp) it ends once the algebraic error is s × the
/// discretization error predicted from the previous cycle. Such a solve ends
/// short of Solver/tolerance: the loop then hands this policy the iteration
/// count extrapolated to the tolerance at the last iterations' rate (and
/// the factor tol^{1/count}), so that T and ρ* keep their meaning. Measured
/// on 42 full solves of six suite problems, stopped early at every
/// iteration from the third: the extrapolation is off by +0.03 iterations
/// on average, 0.36 in absolute value (−2 to +4).

#include <map>
#include <optional>
#include <string>

#include "coadapt/solver/linear_solver.hpp"
#include "coadapt/solver/parameters.hpp"

namespace coadapt {

/// What one cycle measured.
struct SolverObservation {
  int iterations = 0;
  double convergence_factor = 0;
  bool converged = true;
  int n_rows = 0;
  int positive_offdiagonal_rows = 0;    ///< rows with a positive off-diagonal entry
  int bound_violations = 0;             ///< vertices where u_h leaves Problem/solution bounds
  double mesh_anisotropy_max = 1;       ///< largest element anisotropy (Euclidean)
  double metric_quality_min = 1;        ///< smallest element quality in the metric (1 when unknown)
  std::optional<double> estimate;       ///< error estimate η in the norm of the metric (L2: residual L2; H1: residual)
  /// H1 norm: also the energy-norm ZZ estimate. The guard watches both: the
  /// residual overestimates the energy error of unaligned anisotropic meshes
  /// (smooth-aniso's error-only meshes 4×, aligned ones 0.95×), so alone it
  /// took a K⁻¹ alignment that doubled the energy error for an improvement;
  /// ZZ misses the oscillations of a solution that breaks the maximum principle.
  std::optional<double> estimate_zz_energy;
  /// L2 (and Linf) norm: also the interpolation estimate ‖u − Π_h u‖ from the recovered
  /// Hessian. The guard counts a growth only when both L2 estimates show
  /// it: the residual L2 estimate's effectivity depends on the element
  /// shape (smooth-aniso: 0.55 on K⁻¹-aligned meshes of anisotropy 14, 2.2
  /// on the same problem's meshes capped at 7), so alone it read the cap's
  /// 4× smaller L2 error as a 1.75× growth and undid it; the interpolation
  /// estimate's effectivity stays within 0.92–1.02 on those meshes.
  std::optional<double> estimate_interpolation_l2;
  int n_dofs = 0;
  /// The solve ended on the balanced stop: `iterations` and
  /// `convergence_factor` are then extrapolated to Solver/tolerance, and
  /// `iterations_done` is what it took.
  bool balanced = false;
  int iterations_done = 0;
};

/// Element-shape targets for the next metric.
struct ShapeTargets {
  double max_anisotropy = 1e4;  ///< a_max: cap of the metric's size ratio
  double alignment = 0;         ///< w ∈ [0, 1]: weight of the K⁻¹ alignment
  bool k_delaunay = false;      ///< K⁻¹-Delaunay connectivity (M-matrix, maximum principle); w unused
  int acvt_iterations = AcvtOptions{}.iterations;  ///< ACVT iterations of the remesher
};

struct PolicyDecision {
  std::string text;                      ///< e.g. "slow (23 its > 15): alignment 0 -> 0.5; ..."
  std::map<std::string, double> numbers; ///< the measured and the new values
};

class CoadaptationPolicy {
public:
  /// \param diffusion_anisotropy the largest eigenvalue ratio of K over the domain (1: isotropic).
  CoadaptationPolicy(const ProblemFile& file, double diffusion_anisotropy);

  const ShapeTargets& shape() const { return shape_; }
  const AmgOptions& amg() const { return amg_; }

  /// Updates the targets after a cycle and says why.
  PolicyDecision update(const SolverObservation& obs);

private:
  double tolerance_;
  int target_;
  double file_max_anisotropy_, min_quality_, diffusion_anisotropy_;
  int degree_;
  ShapeTargets shape_;
  AmgOptions amg_;
  std::optional<double> last_scaled_estimate_, last_scaled_zz_energy_, last_scaled_interpolation_;
  bool last_tightened_mesh_ = false;
  int guard_order_ = 1;  ///< rate exponent r of the guard: η N^{r/2}
  int last_iterations_ = -1;
  std::optional<AmgOptions> last_amg_;
  bool aggressive_failed_ = false;
  int last_done_ = -1;                 ///< the iterations the last solve did
  /// The error guard took an alignment step back: not again in this run
  /// (retrying it made variable-aniso flip between aligned and unaligned
  /// meshes every cycle, and its vertex counts scatter by ±10 %).
  bool alignment_rejected_ = false;
  /// Likewise the anisotropy cap: no tightening below the value the error
  /// guard restored (internal-layer went 36 → 18 → 26 → 13 → 18).
  double anisotropy_floor_ = 0;
  double last_alignment_step_ = 0, last_anisotropy_step_ = 1;
  /// The count (to tolerance) of the cycle that raised the smoother sweeps
  /// to two, until the next cycle judges the step (-1: none pending).
  int sweeps_raised_at_ = -1;
  bool sweeps_failed_ = false;  ///< the second sweep did not pay: not again
};

}  // namespace coadapt
