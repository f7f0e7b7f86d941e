// The co-adaptation policy: each rule fires on the numbers that should
// trigger it and logs them.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "coadapt/adapt/adaptive_loop.hpp"
#include "coadapt/adapt/convergence_table.hpp"
#include "coadapt/adapt/policy.hpp"
#include "coadapt/adapt/recovery.hpp"
#include "coadapt/mesh/domain.hpp"
#include "coadapt/mesh/io.hpp"
#include "coadapt/solver/parameters.hpp"
#include "test_util.hpp"

using namespace coadapt;

namespace {
ProblemFile file_with(const std::vector<std::string>& sets = {}) {
  return parse_problem_text("", "t.prm", sets);
}

SolverObservation observe(int its, double rho, int violations = 0, double aniso = 2) {
  SolverObservation o;
  o.iterations = its;
  o.convergence_factor = rho;
  o.n_rows = 1000;
  o.positive_offdiagonal_rows = violations;
  o.mesh_anisotropy_max = aniso;
  o.n_dofs = 1000;
  return o;
}
}  // namespace

TEST(Policy, MMatrixViolationsOnAnisotropicDiffusionRaiseTheAlignment) {
  CoadaptationPolicy p(file_with(), 1000.0);
  const auto d = p.update(observe(30, 0.46, 900));
  EXPECT_DOUBLE_EQ(p.shape().alignment, 1.0);
  EXPECT_NE(d.text.find("M-matrix violations in 90 % of rows"), std::string::npos) << d.text;
  EXPECT_DOUBLE_EQ(d.numbers.iterations.value(), 30);
  EXPECT_DOUBLE_EQ(d.numbers.positive_offdiagonal_share.value(), 0.9);
  EXPECT_DOUBLE_EQ(d.numbers.alignment.value(), 1.0);
  EXPECT_DOUBLE_EQ(p.amg().strong_threshold, 0.5);  // anisotropic operator
  // A small violation share steps by one half.
  CoadaptationPolicy q(file_with(), 1000.0);
  q.update(observe(30, 0.46, 100));
  EXPECT_DOUBLE_EQ(q.shape().alignment, 0.5);
  // Isotropic diffusion: no alignment, the anisotropy cap instead.
  CoadaptationPolicy r(file_with(), 1.0);
  const auto dr = r.update(observe(30, 0.46, 900, 100));
  EXPECT_DOUBLE_EQ(r.shape().alignment, 0.0);
  EXPECT_DOUBLE_EQ(r.shape().max_anisotropy, 50.0);
  EXPECT_NE(dr.text.find("a_max"), std::string::npos) << dr.text;
}

TEST(Policy, FastCyclesRelaxAndSlowOnesUndoTheRelaxation) {
  CoadaptationPolicy p(file_with({"Adaptation/max anisotropy=100"}), 1.0);
  p.update(observe(30, 0.46, 0, 100));  // a_max 100 -> 50, two sweeps
  EXPECT_DOUBLE_EQ(p.shape().max_anisotropy, 50);
  EXPECT_DOUBLE_EQ(p.amg().strong_threshold, 0.25) << "isotropic K: no strength-threshold step";
  EXPECT_EQ(p.amg().sweeps, 2);
  const auto d = p.update(observe(5, 0.01));
  EXPECT_NE(d.text.find("fast"), std::string::npos) << d.text;
  EXPECT_DOUBLE_EQ(p.shape().max_anisotropy, 100);
  EXPECT_EQ(p.amg().aggressive_levels, 0) << "two sweeps in use: no aggressive coarsening";

  CoadaptationPolicy q(file_with(), 1.0);
  q.update(observe(5, 0.01));
  EXPECT_EQ(q.amg().aggressive_levels, 1);
  q.update(observe(25, 0.4));
  EXPECT_EQ(q.amg().aggressive_levels, 0);
  q.update(observe(5, 0.01));
  EXPECT_EQ(q.amg().aggressive_levels, 0)
      << "aggressive coarsening failed once (over the target): not again";
  const auto on = q.update(observe(8, 0.1));
  EXPECT_NE(on.text.find("on target"), std::string::npos) << on.text;

  // A trend alone (14 its, growing, target 15) switches it off but may try again.
  CoadaptationPolicy r(file_with(), 1.0);
  r.update(observe(5, 0.01));
  r.update(observe(10, 0.1));
  const auto t = r.update(observe(14, 0.19));
  EXPECT_NE(t.text.find("slow trend"), std::string::npos) << t.text;
  EXPECT_EQ(r.amg().aggressive_levels, 0);
  r.update(observe(5, 0.01));
  EXPECT_EQ(r.amg().aggressive_levels, 1);
}

TEST(Policy, TrendTriggersBeforeTheTargetIsExceeded) {
  CoadaptationPolicy p(file_with(), 1000.0);
  p.update(observe(10, 0.1, 0));
  const auto d = p.update(observe(14, 0.19, 800));  // 14 + 4 > 15
  EXPECT_NE(d.text.find("slow trend"), std::string::npos) << d.text;
  EXPECT_DOUBLE_EQ(p.shape().alignment, 1.0);
}

// Feed-forward on the initial mesh: positive off-diagonals in more than a
// quarter of the rows of an anisotropic operator align the first adapted
// mesh already, while the iterations are still on target.
TEST(Policy, UnalignedAnisotropicOperatorOnTheInitialMeshAlignsAhead) {
  CoadaptationPolicy p(file_with(), 1000.0);
  const auto d = p.update(observe(13, 0.147, 721));
  EXPECT_NE(d.text.find("on target"), std::string::npos) << d.text;
  EXPECT_NE(d.text.find("K^-1 alignment 0 -> 1 before the iterations grow"), std::string::npos)
      << d.text;
  EXPECT_DOUBLE_EQ(p.shape().alignment, 1.0);
  EXPECT_DOUBLE_EQ(p.amg().strong_threshold, 0.5);
  EXPECT_DOUBLE_EQ(d.numbers.alignment.value(), 1.0);
  const auto d2 = p.update(observe(8, 0.05, 600));
  EXPECT_EQ(d2.text.find("alignment"), std::string::npos) << d2.text;
  // Only on the initial mesh: later cycles wait for the iterations.
  CoadaptationPolicy q(file_with(), 1000.0);
  q.update(observe(13, 0.147, 0));
  q.update(observe(13, 0.147, 900));
  EXPECT_DOUBLE_EQ(q.shape().alignment, 0.0);
  // Not for isotropic diffusion, nor for a quarter of the rows or fewer.
  CoadaptationPolicy r(file_with(), 1.0);
  r.update(observe(13, 0.147, 900));
  EXPECT_DOUBLE_EQ(r.shape().alignment, 0.0);
  CoadaptationPolicy s(file_with(), 1000.0);
  s.update(observe(13, 0.147, 250));
  EXPECT_DOUBLE_EQ(s.shape().alignment, 0.0);
  // The error guard undoes it like any alignment step.
  CoadaptationPolicy g(file_with(), 1000.0);
  auto o = observe(13, 0.147, 721);
  o.estimate = 1e-3;
  g.update(o);
  ASSERT_DOUBLE_EQ(g.shape().alignment, 1.0);
  auto o2 = observe(8, 0.05, 600);
  o2.n_dofs = 2000;
  o2.estimate = 1e-3;
  const auto dg = g.update(o2);
  EXPECT_NE(dg.text.find("error guard"), std::string::npos) << dg.text;
  EXPECT_DOUBLE_EQ(g.shape().alignment, 0.0);
}

TEST(Policy, ErrorGuardUndoesAMeshTighteningThatCostAccuracy) {
  CoadaptationPolicy p(file_with(), 1000.0);
  auto o = observe(30, 0.46, 900);
  o.estimate = 1e-3;  // η N^{(p+1)/2} = 1
  p.update(o);
  ASSERT_DOUBLE_EQ(p.shape().alignment, 1.0);
  auto o2 = observe(12, 0.14, 900);
  o2.n_dofs = 2000;
  o2.estimate = 1e-3;  // should have halved: scaled estimate doubled
  const auto d = p.update(o2);
  EXPECT_NE(d.text.find("error guard"), std::string::npos) << d.text;
  EXPECT_DOUBLE_EQ(p.shape().alignment, 0.0);
  EXPECT_NEAR(d.numbers.scaled_estimate_ratio.value(), 2.0, 1e-12);
  // Slow again with the same violations: the rejected alignment stays off,
  // the policy turns to the solver instead.
  auto o3 = observe(30, 0.46, 900);
  o3.n_dofs = 4000;
  o3.estimate = 0.5e-3;
  const auto d3 = p.update(o3);
  EXPECT_NE(d3.text.find("slow"), std::string::npos) << d3.text;
  EXPECT_DOUBLE_EQ(p.shape().alignment, 0.0) << d3.text;
  EXPECT_EQ(d3.text.find("alignment 0 ->"), std::string::npos) << d3.text;
  EXPECT_EQ(p.amg().sweeps, 2) << d3.text;
}

// H1 norm: the guard also watches the energy-norm ZZ estimate. The residual
// estimate overestimates the energy error of unaligned anisotropic meshes,
// so it can fall on an alignment that made the error worse (smooth-aniso:
// residual η N^{1/2} 8.1 -> 3.8, energy-norm ZZ 2.3 -> 4.2, exact 2.3 -> 3.9).
TEST(Policy, ErrorGuardWatchesEveryEstimateGiven) {
  CoadaptationPolicy p(file_with({"Adaptation/norm=H1"}), 1000.0);
  auto o = observe(13, 0.147, 721);
  o.estimate = 0.49;
  o.estimate_zz_energy = 0.14;
  p.update(o);
  ASSERT_DOUBLE_EQ(p.shape().alignment, 1.0);
  auto o2 = observe(8, 0.05, 600);
  o2.n_dofs = 2000;
  o2.estimate = 0.49 / 4;              // the residual: better
  o2.estimate_zz_energy = 0.14 * 1.3;  // ZZ: 1.3·√2 worse, scaled
  const auto d = p.update(o2);
  EXPECT_NE(d.text.find("error guard"), std::string::npos) << d.text;
  EXPECT_DOUBLE_EQ(p.shape().alignment, 0.0);
  EXPECT_NEAR(d.numbers.scaled_estimate_ratio.value(), std::sqrt(2.0) / 4, 1e-12);
  EXPECT_NEAR(d.numbers.scaled_zz_energy_ratio.value(), 1.3 * std::sqrt(2.0), 1e-12);
  // Both within 10 %: the alignment stays.
  CoadaptationPolicy q(file_with({"Adaptation/norm=H1"}), 1000.0);
  q.update(o);
  auto o3 = o2;
  o3.estimate_zz_energy = 0.14 / std::sqrt(2.0) * 1.05;
  const auto d3 = q.update(o3);
  EXPECT_EQ(d3.text.find("error guard"), std::string::npos) << d3.text;
  EXPECT_DOUBLE_EQ(q.shape().alignment, 1.0);
}

TEST(Policy, ErrorGuardSetsAFloorUnderTheAnisotropyCap) {
  CoadaptationPolicy p(file_with({"Adaptation/max anisotropy=100"}), 1.0);
  auto o = observe(30, 0.46, 0, 100);
  o.estimate = 1e-3;
  p.update(o);  // a_max 100 -> 50
  ASSERT_DOUBLE_EQ(p.shape().max_anisotropy, 50);
  auto o2 = observe(12, 0.14, 0, 50);
  o2.n_dofs = 2000;
  o2.estimate = 1e-3;  // the scaled estimate doubled: back by half the step
  const auto d2 = p.update(o2);
  EXPECT_NE(d2.text.find("error guard: a_max back to"), std::string::npos) << d2.text;
  const double restored = p.shape().max_anisotropy;
  EXPECT_NEAR(restored, 50 * std::sqrt(2.0), 1e-9);
  // Slow again: halving would go below the restored cap, so the mesh stays.
  auto o3 = observe(30, 0.46, 0, 70);
  o3.n_dofs = 4000;
  o3.estimate = 0.5e-3;
  const auto d3 = p.update(o3);
  EXPECT_NE(d3.text.find("slow"), std::string::npos) << d3.text;
  EXPECT_DOUBLE_EQ(p.shape().max_anisotropy, restored) << d3.text;
  EXPECT_EQ(d3.text.find("element anisotropy"), std::string::npos) << d3.text;
}

// L2 norm: a growth counts only when the residual and the interpolation
// L2 estimates both show it. Measured on smooth-aniso (initial complexity
// 300, full solves): the cap a_max 1e4 -> 7.06 took the L2 error from
// 2.40e-3 to 5.79e-4 at twice the dofs; the interpolation estimate followed
// (2.27e-3 -> 5.94e-4), the residual L2 one fell only 12 % (1.48e-3 ->
// 1.30e-3: a scaled growth of 1.75) and alone had undone the cap.
TEST(Policy, ErrorGuardInL2NeedsBothL2EstimatesToGrow) {
  for (const bool interpolation_grew : {false, true}) {
    CoadaptationPolicy p(file_with({"Adaptation/max anisotropy=100"}), 1.0);
    auto o = observe(30, 0.46, 0, 100);
    o.n_dofs = 1200;
    o.estimate = 1.478e-3;
    o.estimate_interpolation_l2 = 2.267e-3;
    p.update(o);  // a_max 100 -> 50
    ASSERT_DOUBLE_EQ(p.shape().max_anisotropy, 50);
    auto o2 = observe(13, 0.17, 0, 50);
    o2.n_dofs = 2400;
    o2.estimate = 1.297e-3;
    o2.estimate_interpolation_l2 = interpolation_grew ? 2.267e-3 * 0.6 : 5.942e-4;
    const auto d = p.update(o2);
    EXPECT_NEAR(d.numbers.scaled_estimate_ratio.value(), 2 * 1.297 / 1.478, 1e-12);
    EXPECT_NEAR(d.numbers.scaled_interpolation_ratio.value(),
                2 * o2.estimate_interpolation_l2.value() / 2.267e-3, 1e-12);
    if (interpolation_grew) {  // 1.2 and 1.75: the smaller, 1.2, is a growth
      EXPECT_NE(d.text.find("error guard: a_max back to"), std::string::npos) << d.text;
      EXPECT_NEAR(p.shape().max_anisotropy, 50 * std::sqrt(2.0), 1e-9);
    } else {
      EXPECT_EQ(d.text.find("error guard"), std::string::npos) << d.text;
      EXPECT_DOUBLE_EQ(p.shape().max_anisotropy, 50);
    }
  }
}

TEST(Policy, MaximumPrincipleViolationSwitchesToKDelaunay) {
  CoadaptationPolicy p(file_with(), 1000.0);
  auto o = observe(12, 0.14);
  o.bound_violations = 7;
  const auto d = p.update(o);
  EXPECT_TRUE(p.shape().k_delaunay);
  EXPECT_NE(d.text.find("maximum principle violated at 7 vertices"), std::string::npos) << d.text;
  EXPECT_DOUBLE_EQ(d.numbers.bound_violations.value(), 7);
}

TEST(Policy, BalancedStopsSwitchOnAggressiveCoarseningAndJudgeItOnTheIterationsDone) {
  const auto balanced = [](int done, int extrapolated, double aniso) {
    auto o = observe(extrapolated, std::pow(1e-10, 1.0 / extrapolated), 0, aniso);
    o.balanced = true;
    o.iterations_done = done;
    return o;
  };
  // K⁻¹-aligned (w = 1) elements of anisotropy 30: the operator looks
  // isotropic to AMG.
  CoadaptationPolicy p(file_with({"Co-adaptation/initial alignment=1"}), 1000.0);
  const auto on = p.update(balanced(5, 9, 30));
  EXPECT_EQ(p.amg().aggressive_levels, 1) << on.text;
  EXPECT_NE(on.text.find("balanced stop after 5 its: AMG aggressive coarsening on"),
            std::string::npos)
      << on.text;
  const double a_max = p.shape().max_anisotropy;
  // Its counts, extrapolated to the tolerance, double (30 > T = 15): judged
  // on the 12 done instead, and no mesh step.
  const auto kept = p.update(balanced(12, 30, 30));
  EXPECT_NE(kept.text.find("on target with aggressive coarsening (12 its done <= 20)"),
            std::string::npos)
      << kept.text;
  EXPECT_EQ(p.amg().aggressive_levels, 1);
  EXPECT_DOUBLE_EQ(p.shape().max_anisotropy, a_max);
  EXPECT_DOUBLE_EQ(p.shape().alignment, 1.0);
  EXPECT_DOUBLE_EQ(kept.numbers.iterations_done.value(), 12);
  // 12 → 17 would reach 22 next cycle: off before it does, not again.
  const auto off = p.update(balanced(17, 40, 30));
  EXPECT_NE(off.text.find("slow with aggressive coarsening (17 its done, growing; limit 20)"),
            std::string::npos)
      << off.text;
  EXPECT_EQ(p.amg().aggressive_levels, 0);
  EXPECT_DOUBLE_EQ(p.shape().max_anisotropy, a_max)
      << "the count was aggressive coarsening's: no mesh step";
  p.update(balanced(5, 9, 30));
  EXPECT_EQ(p.amg().aggressive_levels, 0) << "failed once: not again";

  // Stretched elements under an isotropic K (internal-layer): not switched on.
  CoadaptationPolicy q(file_with(), 1.0);
  const auto d = q.update(balanced(5, 9, 40));
  EXPECT_EQ(q.amg().aggressive_levels, 0) << d.text;
  // Nor without a balanced stop (a full solve's 9 iterations).
  CoadaptationPolicy r(file_with({"Co-adaptation/initial alignment=1"}), 1000.0);
  r.update(observe(9, std::pow(1e-10, 1.0 / 9), 0, 30));
  EXPECT_EQ(r.amg().aggressive_levels, 0);
}

TEST(Policy, ASecondSmootherSweepIsJudgedByItsPriceOnTheNextCycle) {
  const auto full = [](int its) { return observe(its, std::pow(1e-10, 1.0 / its)); };
  // Isotropic K, elements of anisotropy 2: rule 3's last step is the sweep.
  CoadaptationPolicy p(file_with(), 1.0);
  const auto raised = p.update(full(20));
  ASSERT_EQ(p.amg().sweeps, 2) << raised.text;
  EXPECT_NE(raised.text.find("AMG smoother sweeps 1 -> 2"), std::string::npos) << raised.text;
  // 14 iterations at 1.6 the price each are 22.4 of the 20 before: back to one.
  const auto judged = p.update(full(14));
  EXPECT_EQ(p.amg().sweeps, 1) << judged.text;
  EXPECT_NE(judged.text.find("second smoother sweep did not pay (14 its x 1.6 >= 20 before)"),
            std::string::npos)
      << judged.text;
  EXPECT_DOUBLE_EQ(judged.numbers.second_sweep_priced_iterations.value(), 1.6 * 14);
  EXPECT_DOUBLE_EQ(judged.numbers.second_sweep_iterations_before.value(), 20);
  const auto again = p.update(full(22));
  EXPECT_EQ(p.amg().sweeps, 1) << "failed once: not again (" << again.text << ")";

  // 24 → 12 iterations (19.2 priced): it pays, and stays.
  CoadaptationPolicy q(file_with(), 1.0);
  q.update(full(24));
  ASSERT_EQ(q.amg().sweeps, 2);
  const auto kept = q.update(full(12));
  EXPECT_EQ(q.amg().sweeps, 2) << kept.text;
  EXPECT_EQ(kept.text.find("did not pay"), std::string::npos) << kept.text;
  EXPECT_DOUBLE_EQ(kept.numbers.second_sweep_priced_iterations.value(), 1.6 * 12);
}

// The price of a shape step: equal error costs error_ratio^{2/r} times the
// vertices; the total time scales by that and by 1 − s + s·solve_ratio.
TEST(Policy, ShapePriceIsTheTotalTimeAtEqualError) {
  ShapePrice p;
  p.error_ratio = 1.5, p.solve_ratio = 0.9, p.solve_share = 0.5, p.rate_order = 1;
  EXPECT_NEAR(p.equal_error_time_ratio(), 2.25 * 0.95, 1e-12);
  EXPECT_FALSE(p.pays());  // saves 10 % of the solve, costs 50 % in error
  p.error_ratio = 1.05, p.solve_ratio = 1.0 / 3, p.rate_order = 2;
  EXPECT_NEAR(p.equal_error_time_ratio(), 1.05 * (0.5 + 0.5 / 3), 1e-12);
  EXPECT_TRUE(p.pays());  // saves 3x of the solve for 5 % in error
  p.error_ratio = 1, p.solve_ratio = 1;
  EXPECT_FALSE(p.pays());  // nothing gained: not taken
}

// The policy prices its anisotropy cap with the error model the loop gives
// it and its own prediction of the solve's saving (the count brought to
// the target at best, the set-up and the rest of the cycle counted too).
TEST(Policy, AnisotropyCapIsTakenOnlyWhenItPaysAtEqualError) {
  const auto file = file_with({"Co-adaptation/target iterations=15"});
  // Anisotropic operator (the accuracy trade is allowed when it pays).
  // 17 iterations against 15: the cap would save about 10 % of the solve;
  // the model says it costs 50 % in error. Refused, with both numbers.
  CoadaptationPolicy p(file, 100.0);
  auto obs = observe(17, 0.22, 0, 100);
  double asked_cap = 0;
  obs.cap_error_ratio = [&](double a) {
    asked_cap = a;
    return 1.5;
  };
  const auto d = p.update(obs);
  EXPECT_DOUBLE_EQ(asked_cap, 50);  // the step rule 2 would take
  EXPECT_DOUBLE_EQ(p.shape().max_anisotropy, 1e4);
  EXPECT_NE(d.text.find("anisotropy cap step refused: predicted error x1.5"), std::string::npos)
      << d.text;
  EXPECT_NEAR(d.numbers.shape_error_ratio.value(), 1.5, 1e-12);
  EXPECT_NEAR(d.numbers.shape_solve_ratio.value(), 20.0 / 22, 1e-12);
  EXPECT_GT(d.numbers.shape_equal_error_time_ratio.value(), 1);
  // 55 iterations against 15: the cap would cut the solve 3x; 5 % in error. Taken.
  CoadaptationPolicy q(file, 100.0);
  auto slow = observe(55, 0.66, 0, 100);
  slow.cap_error_ratio = [](double) { return 1.05; };
  const auto e = q.update(slow);
  EXPECT_DOUBLE_EQ(q.shape().max_anisotropy, 50);
  EXPECT_NEAR(e.numbers.shape_solve_ratio.value(), 1.0 / 3, 1e-12);
  EXPECT_LT(e.numbers.shape_equal_error_time_ratio.value(), 1);
  // The same step where the operator is isotropic: no accuracy is traded.
  CoadaptationPolicy r(file, 1.0);
  const auto f = r.update(slow);
  EXPECT_DOUBLE_EQ(r.shape().max_anisotropy, 1e4);
  EXPECT_NE(f.text.find("isotropic operator: no accuracy traded"), std::string::npos) << f.text;
  // ... unless the model predicts no loss (the cap costs nothing there).
  CoadaptationPolicy s(file, 1.0);
  auto free = slow;
  free.cap_error_ratio = [](double) { return 1.0; };
  s.update(free);
  EXPECT_DOUBLE_EQ(s.shape().max_anisotropy, 50);
}

// The continuous model behind the cap's price: scale-free (a metric and
// its multiple compare equal), the error-optimal shape best, and a cap on
// a strongly anisotropic error model costing what the model's algebra says.
TEST(Policy, ModelErrorComparesShapesAtEqualComplexity) {
  const Mesh mesh = structured_rectangle(20, 20);
  // Q = diag(100, 1): the optimal P1 elements are 10 times longer along y.
  const std::vector<Tensor2> Q(mesh.n_vertices(), Tensor2{100, 0, 1});
  for (const auto norm : {ErrorNorm::L2, ErrorNorm::H1}) {
    Metric optimal = lp_shape(Q, 1, norm);
    Metric scaled = optimal;
    for (auto& t : scaled.tensors) t = 4.0 * t;
    const double e = model_error_at_equal_complexity(mesh, Q, optimal, 1, norm);
    EXPECT_NEAR(model_error_at_equal_complexity(mesh, Q, scaled, 1, norm) / e, 1, 1e-12);
    // Capped at a size ratio of 2 (the optimum is 10): worse in both norms.
    Metric capped = optimal;
    for (auto& t : capped.tensors) t = bound(t, 1e-150, 1e150, 2);
    const double ratio = model_error_at_equal_complexity(mesh, Q, capped, 1, norm) / e;
    EXPECT_GT(ratio, 1.1) << (norm == ErrorNorm::L2 ? "L2" : "H1");
    if (norm == ErrorNorm::L2) {
      // Sizes (h_x, h_y) with h_y/h_x = a at fixed h_x h_y = 1: error
      // 100 h_x² + h_y² = 100/a + a; optimum a = 10 gives 20, a = 2 gives 52.
      EXPECT_NEAR(ratio, 52.0 / 20, 1e-9);
    }
  }
}

// Rule 4 (more ACVT iterations for a poor quality minimum) is priced too:
// it costs no accuracy but lengthens every remesh, so it is taken only when
// the count is far enough over the target for the saving to pay for that.
TEST(Policy, MoreAcvtIterationsAreTakenOnlyWhenTheyPay) {
  const auto file = file_with({"Co-adaptation/target iterations=15"});
  auto near = observe(17, 0.22);
  near.metric_quality_min = 0.1;
  CoadaptationPolicy p(file, 1.0);
  const auto d = p.update(near);
  EXPECT_EQ(p.shape().acvt_iterations, AcvtOptions{}.iterations);
  EXPECT_NE(d.text.find("ACVT iterations step refused"), std::string::npos) << d.text;
  EXPECT_GT(d.numbers.shape_equal_error_time_ratio.value(), 1);
  auto far = observe(60, 0.7);
  far.metric_quality_min = 0.1;
  CoadaptationPolicy q(file, 1.0);
  const auto e = q.update(far);
  EXPECT_EQ(q.shape().acvt_iterations, 2 * AcvtOptions{}.iterations);
  EXPECT_LT(e.numbers.shape_equal_error_time_ratio.value(), 1);
}

// On tetrahedra the solve is a few per cent of a cycle: the feed-forward
// alignment is priced there, and a 3× solve saving no longer pays for 5 %
// of error (1.05^{3/2} in vertices against a 4 % share of the work).
TEST(Policy, OnTetrahedraShapeStepsArePricedAgainstTheLargerRestOfTheCycle) {
  const ProblemFile file = file_with();
  auto first = observe(13, 0.147, 721);
  first.alignment_error_ratio = [](double) { return 1.05; };
  CoadaptationPolicy two(file, 1000.0);
  two.update(first);
  EXPECT_DOUBLE_EQ(two.shape().alignment, 1.0);  // 2D: unpriced
  CoadaptationPolicy three(file, 1000.0, 3);
  const auto d = three.update(first);
  EXPECT_DOUBLE_EQ(three.shape().alignment, 0.0);
  EXPECT_NE(d.text.find("feed-forward alignment step refused"), std::string::npos) << d.text;
  EXPECT_GT(d.numbers.shape_equal_error_time_ratio.value(), 1);
  // Free, and over the target (a saving to price): taken. On target it
  // saves nothing by the price and waits for the iterations to grow.
  auto free = observe(20, 0.3, 721);
  free.alignment_error_ratio = [](double) { return 1.0; };
  CoadaptationPolicy three_free(file, 1000.0, 3);
  three_free.update(free);
  EXPECT_DOUBLE_EQ(three_free.shape().alignment, 1.0);

  auto slow = observe(55, 0.66, 0, 100);
  slow.cap_error_ratio = [](double) { return 1.05; };
  CoadaptationPolicy cap(file, 100.0, 3);
  const auto e = cap.update(slow);
  EXPECT_DOUBLE_EQ(cap.shape().max_anisotropy, 1e4);
  const double share = (10.0 + 55) / (1500 + 10 + 55);
  EXPECT_NEAR(e.numbers.shape_solve_share.value(), share, 1e-12);
  EXPECT_NEAR(e.numbers.shape_equal_error_time_ratio.value(),
              std::pow(1.05, 1.5) * (1 - share + share * 25.0 / 65), 1e-12);
}

// The 3D error guard scales by N^{r/3}: an L² estimate a quarter as large
// at 8× the DoFs is the optimal rate in 3D (no guard), but a loss in 2D.
TEST(Policy, OnTetrahedraTheGuardScalesTheEstimateByTheThreeDimensionalRate) {
  const ProblemFile file = file_with();
  for (const int dim : {2, 3}) {
    CoadaptationPolicy p(file, 1000.0, dim);
    auto o = observe(20, 0.3, 721);
    o.alignment_error_ratio = [](double) { return 1.0; };
    o.estimate = 1e-2;
    p.update(o);
    ASSERT_DOUBLE_EQ(p.shape().alignment, 1.0) << dim;
    auto o2 = observe(8, 0.05, 0);
    o2.n_dofs = 8000;
    o2.estimate = 0.25e-2;
    const auto d = p.update(o2);
    EXPECT_EQ(d.text.find("error guard") != std::string::npos, dim == 2) << dim << ": " << d.text;
  }
}

// No K-Delaunay and no ACVT on tetrahedra: those rules do not act.
TEST(Policy, OnTetrahedraTheMaximumPrincipleAndQualityRulesDoNotAct) {
  CoadaptationPolicy p(file_with(), 1000.0, 3);
  auto o = observe(60, 0.7);
  o.bound_violations = 7;
  o.metric_quality_min = 0.05;
  const auto d = p.update(o);
  EXPECT_FALSE(p.shape().k_delaunay);
  EXPECT_EQ(p.shape().acvt_iterations, AcvtOptions{}.iterations);
  EXPECT_EQ(d.text.find("K-Delaunay"), std::string::npos) << d.text;
  EXPECT_EQ(d.text.find("ACVT"), std::string::npos) << d.text;
}

// A cap that was free when taken is priced again on every cycle's error
// model: where the operator is isotropic, one that now costs 5 % is doubled
// until it costs at most 1 %, and not tightened below that again.
TEST(Policy, AStandingCapThatNowCostsAccuracyIsRelaxedWhereTheOperatorIsIsotropic) {
  const ProblemFile file = file_with();
  CoadaptationPolicy p(file, 1.0);
  auto slow = observe(55, 0.66, 0, 100);
  slow.cap_error_ratio = [](double) { return 1.0; };
  p.update(slow);
  ASSERT_DOUBLE_EQ(p.shape().max_anisotropy, 50);
  // Now: error 1.05 with a cap below 100, 1.004 below 200, 1 above (the
  // ratios are against the current cap's error).
  auto later = observe(12, 0.14, 0, 60);
  later.cap_error_ratio = [](double a) { return (a < 100 ? 1.05 : a < 200 ? 1.004 : 1.0) / 1.05; };
  const auto d = p.update(later);
  EXPECT_DOUBLE_EQ(p.shape().max_anisotropy, 100);
  EXPECT_NEAR(d.numbers.standing_cap_error_ratio.value(), 1.05, 1e-12);
  EXPECT_NE(d.text.find("standing cap a_max 50 now costs x1.05"), std::string::npos) << d.text;
  // Not tightened below it again.
  auto slow_again = observe(55, 0.66, 0, 150);
  slow_again.cap_error_ratio = [](double) { return 1.0; };
  p.update(slow_again);
  EXPECT_GE(p.shape().max_anisotropy, 100);
  // A cap that still costs nothing stays; an anisotropic operator's is left
  // to the error guard.
  CoadaptationPolicy q(file, 1.0);
  q.update(slow);
  auto free = observe(12, 0.14, 0, 60);
  free.cap_error_ratio = [](double a) { return a < 100 ? 1.0 : 0.999; };
  q.update(free);
  EXPECT_DOUBLE_EQ(q.shape().max_anisotropy, 50);
  CoadaptationPolicy r(file, 100.0);
  auto slow_r = slow;
  r.update(slow_r);
  ASSERT_DOUBLE_EQ(r.shape().max_anisotropy, 50);
  r.update(later);
  EXPECT_DOUBLE_EQ(r.shape().max_anisotropy, 50);
}

// On tetrahedra an anisotropic K gets the strength threshold 0.9 on the first
// cycle (measured faster than 0.5–0.75 and the 3D default 0.6); an isotropic
// one keeps its threshold, and triangles keep rule 3's 0.5.
TEST(Policy, OnTetrahedraAnAnisotropicOperatorGetsItsThresholdOnTheFirstCycle) {
  const ProblemFile file = file_with({"Solver/amg strong threshold=0.6"});
  CoadaptationPolicy p(file, 100.0, 3);
  const auto d = p.update(observe(4, 0.002));
  EXPECT_DOUBLE_EQ(p.amg().strong_threshold, 0.9);
  EXPECT_NE(d.text.find("AMG strong threshold 0.6 -> 0.9"), std::string::npos) << d.text;
  CoadaptationPolicy iso(file, 1.0, 3);
  iso.update(observe(4, 0.002));
  EXPECT_DOUBLE_EQ(iso.amg().strong_threshold, 0.6);
  CoadaptationPolicy two(file, 100.0);
  two.update(observe(4, 0.002));
  EXPECT_DOUBLE_EQ(two.amg().strong_threshold, 0.6);
}

// A slow cycle with aggressive coarsening on is first the coarsening's
// doing: it goes off, and the anisotropy cap waits for a slow cycle without
// it.
TEST(Policy, AggressiveCoarseningIsBlamedBeforeTheMesh) {
  CoadaptationPolicy p(file_with(), 1.0);
  p.update(observe(4, 0.002));
  ASSERT_EQ(p.amg().aggressive_levels, 1);
  auto slow = observe(19, 0.3, 0, 28);
  slow.cap_error_ratio = [](double) { return 1.0; };
  const auto d = p.update(slow);
  EXPECT_EQ(p.amg().aggressive_levels, 0);
  EXPECT_DOUBLE_EQ(p.shape().max_anisotropy, 1e4);
  EXPECT_EQ(d.text.find("a_max"), std::string::npos) << d.text;
  const auto e = p.update(slow);
  EXPECT_DOUBLE_EQ(p.shape().max_anisotropy, 14);
  EXPECT_NE(e.text.find("a_max 1e+04 -> 14"), std::string::npos) << e.text;
}
