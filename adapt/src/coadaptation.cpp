#include "coadapt/adapt/coadaptation.hpp"

#include <algorithm>
#include <cmath>
#include <sstream>

namespace coadapt {

namespace {
// BoomerAMG's strength threshold for an anisotropic K (rule 3 in the header).
constexpr double kAnisotropicThreshold = 0.5;
// An iteration with two smoother sweeps per level, in iterations with one
// (rule 3's judgement of the second sweep; measured in the header).
constexpr double kSecondSweepCost = 1.6;

std::string fmt(double x) {
  std::ostringstream o;
  o.precision(3);
  o << x;
  return o.str();
}
}  // namespace

CoadaptationPolicy::CoadaptationPolicy(const ProblemFile& file, double diffusion_anisotropy)
    : tolerance_(file.solver.tolerance),
      target_(file.coadaptation.target_iterations),
      file_max_anisotropy_(file.adaptation.max_anisotropy),
      min_quality_(file.coadaptation.min_quality),
      diffusion_anisotropy_(diffusion_anisotropy),
      degree_(file.discretization.degree),
      amg_(file.solver.amg) {
  shape_.max_anisotropy = file.adaptation.max_anisotropy;
  shape_.acvt_iterations = file.adaptation.acvt_iterations;
  shape_.alignment = file.coadaptation.initial_alignment;
  guard_order_ = file.adaptation.norm == "H1" ? degree_ : degree_ + 1;
}

PolicyDecision CoadaptationPolicy::update(const SolverObservation& obs) {
  PolicyDecision d;
  const double rho_target = std::pow(tolerance_, 1.0 / target_);
  const double violation_share =
      obs.n_rows > 0 ? static_cast<double>(obs.positive_offdiagonal_rows) / obs.n_rows : 0.0;
  auto& n = d.numbers;
  n["iterations"] = obs.iterations;
  n["convergence_factor"] = obs.convergence_factor;
  n["target_iterations"] = target_;
  n["target_convergence_factor"] = rho_target;
  n["positive_offdiagonal_share"] = violation_share;
  n["mesh_anisotropy_max"] = obs.mesh_anisotropy_max;
  n["metric_quality_min"] = obs.metric_quality_min;
  n["diffusion_anisotropy"] = diffusion_anisotropy_;

  std::vector<std::string> actions;
  // Rule 5 applies only where the observed mesh makes the operator look
  // isotropic to AMG in its own frame (K⁻¹-aligned or K-Delaunay elements,
  // or elements of anisotropy ≤ 8): on internal-layer's stretched elements
  // under an isotropic K one level took 6 → 29 iterations.
  const bool amg_sees_isotropic = shape_.k_delaunay || shape_.alignment >= 1 || obs.mesh_anisotropy_max <= 8;
  // Anisotropic operator: a higher strength threshold (rule 3; measured in the header).
  const auto raise_threshold = [&] {
    actions.push_back("anisotropic operator: AMG strong threshold " + fmt(amg_.strong_threshold) + " -> " +
                      fmt(kAnisotropicThreshold));
    amg_.strong_threshold = kAnisotropicThreshold;
  };
  const bool first = last_iterations_ < 0;  // the initial mesh's solve
  // The trend counts only when the AMG settings did not change in between.
  const bool same_amg = last_amg_ && last_amg_->strong_threshold == amg_.strong_threshold &&
                        last_amg_->aggressive_levels == amg_.aggressive_levels &&
                        last_amg_->smoother == amg_.smoother && last_amg_->sweeps == amg_.sweeps;
  const bool trend = last_iterations_ >= 0 && same_amg &&
                     obs.iterations + (obs.iterations - last_iterations_) > target_;
  const bool over = !obs.converged || obs.iterations > target_ || obs.convergence_factor > rho_target;
  last_amg_ = amg_;
  const bool slow =
      !obs.converged || obs.iterations > target_ || obs.convergence_factor > rho_target || trend;
  last_iterations_ = obs.iterations;
  const bool fast = obs.converged && obs.iterations <= target_ / 2 &&
                    obs.convergence_factor <= rho_target * rho_target;

  // Error guard: the estimate scaled by the optimal rate, η N^{p/2}.
  // Every estimate given counts: the largest growth decides.
  const auto scale = [&](const std::optional<double>& eta) -> std::optional<double> {
    if (!eta || obs.n_dofs <= 0) return std::nullopt;
    return *eta * std::pow(obs.n_dofs, 0.5 * guard_order_);
  };
  const std::optional<double> scaled = scale(obs.estimate), scaled_zz = scale(obs.estimate_zz_energy),
                              scaled_interp = scale(obs.estimate_interpolation_l2);
  double growth = 0;
  if (last_tightened_mesh_) {
    if (scaled && last_scaled_estimate_) {
      double g = *scaled / *last_scaled_estimate_;
      n["scaled_estimate_ratio"] = g;
      // L2: only a growth both L2 estimates show (see SolverObservation).
      if (scaled_interp && last_scaled_interpolation_) {
        const double gi = *scaled_interp / *last_scaled_interpolation_;
        n["scaled_interpolation_ratio"] = gi;
        g = std::min(g, gi);
      }
      growth = std::max(growth, g);
    }
    if (scaled_zz && last_scaled_zz_energy_) {
      n["scaled_zz_energy_ratio"] = *scaled_zz / *last_scaled_zz_energy_;
      growth = std::max(growth, *scaled_zz / *last_scaled_zz_energy_);
    }
  }
  bool guard = false;
  if (growth > 1.10) {
    guard = true;
    if (last_alignment_step_ > 0) {
      shape_.alignment = std::max(0.0, shape_.alignment - last_alignment_step_);
      alignment_rejected_ = true;
      actions.push_back("error guard (eta N^{r/2} grew " + fmt(growth) + "x): alignment back to " +
                        fmt(shape_.alignment) + " (not raised again)");
    }
    if (last_anisotropy_step_ < 1) {
      // Half the step back (geometrically): all of it would give back the
      // iterations the step removed.
      shape_.max_anisotropy =
          std::min(file_max_anisotropy_, shape_.max_anisotropy / std::sqrt(last_anisotropy_step_));
      anisotropy_floor_ = std::max(anisotropy_floor_, shape_.max_anisotropy);
      actions.push_back("error guard: a_max back to " + fmt(shape_.max_anisotropy) + " (not below again)");
    }
  }
  last_tightened_mesh_ = false;
  last_alignment_step_ = 0;
  last_anisotropy_step_ = 1;

  // Rule 3's second smoother sweep, judged by its price on the first cycle
  // that used it (whatever else changed with it: a sweep that only shares
  // the credit is not worth its cost either).
  if (sweeps_raised_at_ >= 0) {
    const double priced = kSecondSweepCost * obs.iterations;
    n["second_sweep_priced_iterations"] = priced;
    n["second_sweep_iterations_before"] = sweeps_raised_at_;
    if (amg_.sweeps == 2 && (!obs.converged || priced >= sweeps_raised_at_)) {
      amg_.sweeps = 1;
      sweeps_failed_ = true;
      actions.push_back("second smoother sweep did not pay (" + std::to_string(obs.iterations) + " its x " +
                        fmt(kSecondSweepCost) + " >= " + std::to_string(sweeps_raised_at_) +
                        " before): AMG smoother sweeps 2 -> 1 (not again in this run)");
    }
    sweeps_raised_at_ = -1;
  }
  n["bound_violations"] = obs.bound_violations;
  if (obs.bound_violations > 0 && diffusion_anisotropy_ > 1.5 && !shape_.k_delaunay) {
    shape_.k_delaunay = true;
    shape_.alignment = 0;
    actions.push_back("maximum principle violated at " + std::to_string(obs.bound_violations) +
                      " vertices: K-Delaunay connectivity (vertices from the error metric, Delaunay in K^-1)");
  }
  // Feed-forward on the initial mesh: an anisotropic operator that its
  // mesh leaves unaligned (positive off-diagonals in more than a quarter of
  // the rows) makes AMG slower with every refinement (smooth-aniso: 13 → 36
  // iterations over 7 cycles); align from the first adapted mesh instead
  // of waiting for the iterations to show it. Undone by the error guard
  // like any alignment step.
  bool aligned_ahead = false;
  if (first && !shape_.k_delaunay && !alignment_rejected_ && violation_share > 0.25 &&
      diffusion_anisotropy_ > 8 && shape_.alignment < 1) {
    const double before = shape_.alignment;
    shape_.alignment = 1;
    last_alignment_step_ = 1 - before;
    last_tightened_mesh_ = true;
    aligned_ahead = true;
    actions.push_back("M-matrix violations in " + fmt(100 * violation_share) + " % of rows, diffusion anisotropy " +
                      fmt(diffusion_anisotropy_) + ": K^-1 alignment " + fmt(before) +
                      " -> 1 before the iterations grow");
    if (amg_.strong_threshold < kAnisotropicThreshold) raise_threshold();
  }
  std::string verdict;
  // Rule 5: balanced stop with aggressive coarsening for the set-up.
  const int aggressive_limit = std::max(target_, 4 * target_ / 3);
  // Whichever rule switched it on: a balanced stop's count with aggressive
  // coarsening is judged on the iterations done.
  const bool setup_rule_on = obs.balanced && amg_.aggressive_levels > 0 && amg_sees_isotropic;
  const int done = obs.balanced ? obs.iterations_done : obs.iterations;
  n["iterations_done"] = done;
  if (setup_rule_on) {
    n["aggressive_iteration_limit"] = aggressive_limit;
    // The trend as in rule 3: the growth from the last cycle, continued one
    // cycle, must stay within the limit (the next mesh is twice as large).
    const bool growing = last_done_ >= 0 && done + (done - last_done_) > aggressive_limit;
    if (!obs.converged || done > aggressive_limit || growing) {
      verdict = "slow with aggressive coarsening (" + std::to_string(done) + " its done" +
                (done > aggressive_limit ? " > " : ", growing; limit ") + std::to_string(aggressive_limit) + ")";
      amg_.aggressive_levels = 0;
      aggressive_failed_ = true;
      actions.push_back("AMG aggressive coarsening off (not again in this run)");
    } else {
      verdict = "on target with aggressive coarsening (" + std::to_string(done) + " its done <= " +
                std::to_string(aggressive_limit) + ")";
    }
  } else if (slow) {
    verdict = !obs.converged ? "not converged"
              : (obs.iterations > target_ || obs.convergence_factor > rho_target)
                  ? "slow (" + std::to_string(obs.iterations) + " its, rho " + fmt(obs.convergence_factor) +
                        " vs target " + std::to_string(target_) + " its, rho " + fmt(rho_target) + ")"
                  : "slow trend (" + std::to_string(obs.iterations) + " its, growing; target " +
                        std::to_string(target_) + ")";
    bool mesh_step = false;
    if (!aligned_ahead && !guard && !alignment_rejected_ && !shape_.k_delaunay && violation_share > 0.005 &&
        diffusion_anisotropy_ > 1.5 && shape_.alignment < 1) {
      const double before = shape_.alignment;
      shape_.alignment = std::min(1.0, before + (violation_share > 0.25 ? 1.0 : 0.5));
      last_alignment_step_ = shape_.alignment - before;
      actions.push_back("M-matrix violations in " + fmt(100 * violation_share) + " % of rows: K^-1 alignment " +
                        fmt(before) + " -> " + fmt(shape_.alignment));
      mesh_step = true;
    }
    const double tightened = std::max(4.0, std::min(shape_.max_anisotropy, obs.mesh_anisotropy_max) / 2);
    if (over && !aligned_ahead && !guard && !mesh_step && obs.mesh_anisotropy_max > 8 && shape_.max_anisotropy > 4 &&
        tightened >= anisotropy_floor_) {
      const double before = shape_.max_anisotropy;
      shape_.max_anisotropy = tightened;
      last_anisotropy_step_ = shape_.max_anisotropy / before;
      actions.push_back("element anisotropy " + fmt(obs.mesh_anisotropy_max) + ": a_max " + fmt(before) + " -> " +
                        fmt(shape_.max_anisotropy));
      mesh_step = true;
    }
    last_tightened_mesh_ = mesh_step || aligned_ahead;
    if (amg_.aggressive_levels > 0) {
      amg_.aggressive_levels = 0;
      // Hysteresis: not again in this run once it was over the target (a
      // trend alone is a forecast: a later fast cycle may try it again).
      aggressive_failed_ = aggressive_failed_ || over;
      actions.push_back("AMG aggressive coarsening off");
    } else if (diffusion_anisotropy_ > 8 && amg_.strong_threshold < kAnisotropicThreshold) {
      raise_threshold();
    } else if (over && amg_.sweeps < 2 && !sweeps_failed_) {
      amg_.sweeps = 2;
      sweeps_raised_at_ = obs.iterations;
      actions.push_back("AMG smoother sweeps 1 -> 2");
    }
    if (over && obs.metric_quality_min < min_quality_ && shape_.acvt_iterations < 40) {
      const int before = shape_.acvt_iterations;
      shape_.acvt_iterations = std::min(40, std::max(5, 2 * before));
      actions.push_back("quality min " + fmt(obs.metric_quality_min) + " < " + fmt(min_quality_) +
                        ": ACVT iterations " + std::to_string(before) + " -> " +
                        std::to_string(shape_.acvt_iterations));
    }
  } else if (fast) {
    verdict = "fast (" + std::to_string(obs.iterations) + " its, rho " + fmt(obs.convergence_factor) + ")";
    if (!guard && shape_.max_anisotropy < file_max_anisotropy_) {
      const double before = shape_.max_anisotropy;
      shape_.max_anisotropy = std::min(file_max_anisotropy_, 2 * before);
      actions.push_back("a_max " + fmt(before) + " -> " + fmt(shape_.max_anisotropy));
    }
    if (amg_.aggressive_levels == 0 && !aggressive_failed_ && amg_.sweeps == 1) {
      amg_.aggressive_levels = 1;
      actions.push_back("AMG aggressive coarsening on 1 level (cheaper set-up)");
    }
  } else {
    verdict = "on target (" + std::to_string(obs.iterations) + " its, rho " + fmt(obs.convergence_factor) + ")";
  }
  if (!setup_rule_on && !slow && obs.balanced && !aggressive_failed_ && amg_.aggressive_levels == 0 &&
      amg_.sweeps == 1 && amg_sees_isotropic && 2 * done <= aggressive_limit) {
    amg_.aggressive_levels = 1;
    actions.push_back("balanced stop after " + std::to_string(obs.iterations_done) +
                      " its: AMG aggressive coarsening on 1 level (halves the set-up)");
  }
  last_done_ = done;
  if (scaled) last_scaled_estimate_ = scaled;
  if (scaled_zz) last_scaled_zz_energy_ = scaled_zz;
  if (scaled_interp) last_scaled_interpolation_ = scaled_interp;

  d.text = verdict + (actions.empty() ? ": keep" : ": ");
  for (std::size_t i = 0; i < actions.size(); ++i) d.text += (i ? "; " : "") + actions[i];
  n["a_max"] = shape_.max_anisotropy;
  n["alignment"] = shape_.alignment;
  n["k_delaunay"] = shape_.k_delaunay ? 1 : 0;
  n["acvt_iterations"] = shape_.acvt_iterations;
  n["amg_strong_threshold"] = amg_.strong_threshold;
  n["amg_aggressive_levels"] = amg_.aggressive_levels;
  n["amg_sweeps"] = amg_.sweeps;
  return d;
}

}  // namespace coadapt
