#pragma once
/// \file adaptive_loop.hpp
/// `coadapt adapt`: the mesh–solver co-adaptation loop of DESIGN.md.
///
/// Cycle 0 solves on the initial mesh. Cycle k ≥ 1 recovers the error model
/// from cycle k − 1's solution, builds the Lp-optimal metric for
/// N_k = initial complexity × growth^{k−1} vertices, applies the policy's
/// shape targets (anisotropy cap, K⁻¹ alignment) when co-adaptation is on,
/// bounds and gradates it, remeshes (unit mesh + ACVT), assembles, solves
/// with the policy's BoomerAMG parameters, estimates the error (ZZ and
/// residual), runs the CG-Jacobi diagnostic on the same matrix, and lets the
/// policy decide the next targets from what the solver measured.

#include "coadapt/adapt/convergence_table.hpp"
#include "coadapt/adapt/study.hpp"
#include "coadapt/solver/parameters.hpp"

namespace coadapt {

/// Runs the loop with `file.coadaptation.enabled` deciding between the
/// co-adapted and the error-only variant. Solver failures do not stop it
/// (their status is in the cycle's record); a remesher that cannot reach the
/// metric keeps its best valid mesh and the cycle's decision says so.
StudyReport run_adaptive_study(const ProblemFile& file, const StudyOptions& options);

}  // namespace coadapt
