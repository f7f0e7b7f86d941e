#include "coadapt/adapt/diagnostics.hpp"

namespace coadapt {

#define COADAPT_FIELD(S, name) \
  { #name, &S::name }

const std::vector<std::pair<const char*, std::optional<double> CycleDiagnostics::*>>&
diagnostics_fields() {
  using D = CycleDiagnostics;
  static const std::vector<std::pair<const char*, std::optional<double> D::*>> fields{
      COADAPT_FIELD(D, target_vertices),
      COADAPT_FIELD(D, asked_vertices),
      COADAPT_FIELD(D, count_adjustment),
      COADAPT_FIELD(D, count_corrections),
      COADAPT_FIELD(D, k_delaunay_flips),
      COADAPT_FIELD(D, k_delaunay_flips_after_acvt),
      COADAPT_FIELD(D, metric_quality_min),
      COADAPT_FIELD(D, metric_quality_mean),
      COADAPT_FIELD(D, stopping_predicted_estimate),
      COADAPT_FIELD(D, stopping_energy_tolerance),
      COADAPT_FIELD(D, stopping_share),
      COADAPT_FIELD(D, stopping_share_before_resolve),
      COADAPT_FIELD(D, stopping_resolves),
      COADAPT_FIELD(D, stopping_bounds_resolves),
      COADAPT_FIELD(D, iterations_to_tolerance),
      COADAPT_FIELD(D, positive_offdiagonal),
      COADAPT_FIELD(D, positive_offdiagonal_rows),
      COADAPT_FIELD(D, cg_jacobi_iterations),
      COADAPT_FIELD(D, cg_jacobi_converged),
      COADAPT_FIELD(D, cg_jacobi_convergence_factor),
      COADAPT_FIELD(D, estimate_zz),
      COADAPT_FIELD(D, estimate_residual),
      COADAPT_FIELD(D, estimate_zz_energy),
      COADAPT_FIELD(D, estimate_residual_L2),
      COADAPT_FIELD(D, estimate_interpolation_L2),
      COADAPT_FIELD(D, effectivity_zz),
      COADAPT_FIELD(D, effectivity_residual),
      COADAPT_FIELD(D, u_h_min),
      COADAPT_FIELD(D, u_h_max),
      COADAPT_FIELD(D, bound_violations),
      COADAPT_FIELD(D, error_integration_s),
  };
  return fields;
}

const std::vector<std::pair<const char*, std::optional<double> PolicyNumbers::*>>& policy_fields() {
  using P = PolicyNumbers;
  static const std::vector<std::pair<const char*, std::optional<double> P::*>> fields{
      COADAPT_FIELD(P, iterations),
      COADAPT_FIELD(P, convergence_factor),
      COADAPT_FIELD(P, target_iterations),
      COADAPT_FIELD(P, target_convergence_factor),
      COADAPT_FIELD(P, positive_offdiagonal_share),
      COADAPT_FIELD(P, mesh_anisotropy_max),
      COADAPT_FIELD(P, metric_quality_min),
      COADAPT_FIELD(P, diffusion_anisotropy),
      COADAPT_FIELD(P, bound_violations),
      COADAPT_FIELD(P, iterations_done),
      COADAPT_FIELD(P, scaled_estimate_ratio),
      COADAPT_FIELD(P, scaled_interpolation_ratio),
      COADAPT_FIELD(P, scaled_zz_energy_ratio),
      COADAPT_FIELD(P, second_sweep_priced_iterations),
      COADAPT_FIELD(P, second_sweep_iterations_before),
      COADAPT_FIELD(P, aggressive_iteration_limit),
      COADAPT_FIELD(P, shape_error_ratio),
      COADAPT_FIELD(P, shape_solve_ratio),
      COADAPT_FIELD(P, shape_solve_share),
      COADAPT_FIELD(P, shape_equal_error_time_ratio),
      COADAPT_FIELD(P, standing_cap_error_ratio),
      COADAPT_FIELD(P, a_max),
      COADAPT_FIELD(P, alignment),
      COADAPT_FIELD(P, k_delaunay),
      COADAPT_FIELD(P, acvt_iterations),
      COADAPT_FIELD(P, amg_strong_threshold),
      COADAPT_FIELD(P, amg_aggressive_levels),
      COADAPT_FIELD(P, amg_sweeps),
  };
  return fields;
}

#undef COADAPT_FIELD

}  // namespace coadapt
