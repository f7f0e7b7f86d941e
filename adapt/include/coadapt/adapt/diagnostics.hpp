#pragma once
/// \file diagnostics.hpp
/// The numbers a cycle records beside its convergence-table row: what the
/// loop measured (`CycleDiagnostics`) and what the co-adaptation policy
/// judged and set (`PolicyNumbers`). Both are plain structs; their JSON
/// names are listed once, in `diagnostics_fields` and `policy_fields`, and
/// report.json's `coadaptation` object is written from those lists alone.

#include <optional>
#include <utility>
#include <vector>

namespace coadapt {

/// What the loop measured on a cycle; a field is empty when the cycle did
/// not measure it (the error-only loop, no exact solution, no bounds ...).
struct CycleDiagnostics {
  using Value = std::optional<double>;
  // next mesh
  Value target_vertices,
      asked_vertices;       ///< the cycle's vertex target, and the count asked of the remesher
  Value count_adjustment;   ///< vertices split in (> 0) or collapsed out to reach the target
  Value count_corrections;  ///< 3D: remeshes done again, the metric rescaled, for a count far off
  Value k_delaunay_flips, k_delaunay_flips_after_acvt;  ///< flips to K⁻¹-Delaunay (K-Delaunay mode)
  Value metric_quality_min, metric_quality_mean;  ///< the mesh against its metric, sampled again
  // solve
  Value stopping_predicted_estimate;  ///< balanced stop: the discretization error predicted for
                                      ///< this cycle
  Value
      stopping_energy_tolerance;  ///< balanced stop: the algebraic error it stops at (energy norm)
  Value stopping_share;           ///< the realised algebraic / discretization error share
  Value stopping_share_before_resolve;
  Value stopping_resolves,
      stopping_bounds_resolves;   ///< 1 when a balanced stop was solved on (why)
  Value iterations_to_tolerance;  ///< the policy's count: extrapolated to Solver/tolerance
  Value positive_offdiagonal;     ///< positive off-diagonal stiffness entries (M-matrix violations)
  Value positive_offdiagonal_rows;  ///< rows with one
  Value cg_jacobi_iterations, cg_jacobi_converged,
      cg_jacobi_convergence_factor;  ///< the CG diagnostic
  // estimate
  Value estimate_zz, estimate_residual;  ///< H1 estimates
  Value estimate_zz_energy;              ///< the energy-norm ZZ estimate
  Value estimate_residual_L2, estimate_interpolation_L2;
  Value effectivity_zz, effectivity_residual;  ///< against the exact H1 error
  Value u_h_min, u_h_max;                      ///< the discrete solution's range
  Value bound_violations;                      ///< vertices outside Problem/solution bounds
  Value error_integration_s;                   ///< solve: seconds of the exact-error integration
};

/// What a policy update judged (its inputs and thresholds) and set (the new
/// targets). The optional ones appear only when the rule behind them ran.
struct PolicyNumbers {
  using Value = std::optional<double>;
  Value iterations, convergence_factor, target_iterations, target_convergence_factor;
  Value positive_offdiagonal_share, mesh_anisotropy_max, metric_quality_min, diffusion_anisotropy;
  Value bound_violations, iterations_done;
  Value scaled_estimate_ratio, scaled_interpolation_ratio,
      scaled_zz_energy_ratio;  ///< the error guard
  Value second_sweep_priced_iterations,
      second_sweep_iterations_before;  ///< the second sweep's price
  Value aggressive_iteration_limit;    ///< rule 5's limit L
  /// The price of a shape step considered (anisotropy cap or alignment):
  /// predicted error ratio at equal N, solve-time ratio, solve share, and
  /// the total time at equal error with / without (taken when < 1).
  Value shape_error_ratio, shape_solve_ratio, shape_solve_share, shape_equal_error_time_ratio;
  /// The standing anisotropy cap, priced again: the predicted error with it
  /// over without it on this cycle's error model (isotropic operators).
  Value standing_cap_error_ratio;
  // the targets for the next cycle
  Value a_max, alignment, k_delaunay, acvt_iterations;
  Value amg_strong_threshold, amg_aggressive_levels, amg_sweeps;
};

/// Each field's JSON name and member, in one list per struct.
const std::vector<std::pair<const char*, std::optional<double> CycleDiagnostics::*>>&
diagnostics_fields();
const std::vector<std::pair<const char*, std::optional<double> PolicyNumbers::*>>& policy_fields();

}  // namespace coadapt
