#pragma once
/// \file adaptive_loop.hpp
/// `coadapt adapt`: the mesh–solver co-adaptation loop (docs/design.md).
///
/// Cycle 0 solves on the initial mesh. Cycle k ≥ 1 recovers the error model
/// from cycle k − 1's solution, builds the Lp-optimal metric for
/// N_k = initial complexity × growth^{k−1} vertices, applies the policy's
/// shape targets (anisotropy cap, K⁻¹ alignment) when co-adaptation is on,
/// bounds and gradates it, remeshes (unit mesh + ACVT), assembles, solves
/// with the policy's BoomerAMG parameters, estimates the error (ZZ and
/// residual), runs the CG-Jacobi diagnostic on the same matrix, and lets the
/// policy decide the next targets from what the solver measured.
///
/// On a 3D problem (P1 on tetrahedra) the cycle has the same phases with
/// the tetrahedral remesher, the ZZ and interpolation estimates, and the
/// same policy without its K-Delaunay and ACVT rules (policy.hpp).

#include <memory>
#include <utility>

#include "coadapt/adapt/convergence_table.hpp"
#include "coadapt/adapt/study.hpp"
#include "coadapt/solver/parameters.hpp"

namespace coadapt {

namespace detail {
struct LoopRun;
}

/// Runs the loop with `file.coadaptation.enabled` deciding between the
/// co-adapted and the error-only variant. Solver failures do not stop it
/// (their status is in the cycle's record); a remesher that cannot reach the
/// metric keeps its best valid mesh and the cycle's decision says so.
StudyReport run_adaptive_study(const ProblemFile& file, const StudyOptions& options);

/// The same loop a cycle at a time: `run_adaptive_study` is
/// `while (!run.done()) run.step(); return run.finish();`.
class AdaptiveRun {
 public:
  /// Checks the problem and the memory budget, builds the initial mesh
  /// (cycle 0's mesh time).
  AdaptiveRun(const ProblemFile& file, const StudyOptions& options);
  ~AdaptiveRun();
  AdaptiveRun(AdaptiveRun&&) noexcept;
  AdaptiveRun& operator=(AdaptiveRun&&) noexcept;

  /// Whether every cycle has run.
  bool done() const;
  /// Runs the next cycle (its files are written when the options say so).
  void step();
  /// Writes convergence.svg (when asked) and hands over the report.
  StudyReport finish();

 private:
  struct State;
  std::unique_ptr<State> state_;           // a 2D problem's loop
  std::unique_ptr<detail::LoopRun> run3_;  // a 3D problem's (adaptive_loop3.cpp)
};

/// Two loops (the co-adapted and the error-only one) interleaved cycle by
/// cycle, the first one first on even cycles and second on odd ones: the
/// machine's speed drifts by tens of per cent over seconds on shared hosts,
/// so the time ratios compare cycles measured moments apart, not one loop
/// measured a minute after the other.
std::pair<StudyReport, StudyReport> run_adaptive_comparison(const ProblemFile& first,
                                                            const StudyOptions& first_options,
                                                            const ProblemFile& second,
                                                            const StudyOptions& second_options);

}  // namespace coadapt
