// The co-adaptation policy: each rule fires on the numbers that should
// trigger it, logs them, and the loop built on it behaves (valid meshes,
// rates, effectivity, maximum principle, determinism).
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "coadapt/adapt/adaptive_loop.hpp"
#include "coadapt/adapt/coadaptation.hpp"
#include "coadapt/adapt/convergence_table.hpp"
#include "coadapt/adapt/recovery.hpp"
#include "coadapt/mesh/io.hpp"
#include "coadapt/solver/parameters.hpp"
#include "test_util.hpp"

using namespace coadapt;

namespace {
ProblemFile file_with(const std::vector<std::string>& sets = {}) { return parse_problem_text("", "t.prm", sets); }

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
  EXPECT_DOUBLE_EQ(d.numbers.at("iterations"), 30);
  EXPECT_DOUBLE_EQ(d.numbers.at("positive_offdiagonal_share"), 0.9);
  EXPECT_DOUBLE_EQ(d.numbers.at("alignment"), 1.0);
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
  EXPECT_EQ(q.amg().aggressive_levels, 0) << "aggressive coarsening failed once (over the target): not again";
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
  EXPECT_NE(d.text.find("K^-1 alignment 0 -> 1 before the iterations grow"), std::string::npos) << d.text;
  EXPECT_DOUBLE_EQ(p.shape().alignment, 1.0);
  EXPECT_DOUBLE_EQ(p.amg().strong_threshold, 0.5);
  EXPECT_DOUBLE_EQ(d.numbers.at("alignment"), 1.0);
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
  EXPECT_NEAR(d.numbers.at("scaled_estimate_ratio"), 2.0, 1e-12);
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
  o2.estimate = 0.49 / 4;             // the residual: better
  o2.estimate_zz_energy = 0.14 * 1.3;  // ZZ: 1.3·√2 worse, scaled
  const auto d = p.update(o2);
  EXPECT_NE(d.text.find("error guard"), std::string::npos) << d.text;
  EXPECT_DOUBLE_EQ(p.shape().alignment, 0.0);
  EXPECT_NEAR(d.numbers.at("scaled_estimate_ratio"), std::sqrt(2.0) / 4, 1e-12);
  EXPECT_NEAR(d.numbers.at("scaled_zz_energy_ratio"), 1.3 * std::sqrt(2.0), 1e-12);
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
    EXPECT_NEAR(d.numbers.at("scaled_estimate_ratio"), 2 * 1.297 / 1.478, 1e-12);
    EXPECT_NEAR(d.numbers.at("scaled_interpolation_ratio"), 2 * o2.estimate_interpolation_l2.value() / 2.267e-3, 1e-12);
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
  EXPECT_DOUBLE_EQ(d.numbers.at("bound_violations"), 7);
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
  EXPECT_NE(on.text.find("balanced stop after 5 its: AMG aggressive coarsening on"), std::string::npos) << on.text;
  const double a_max = p.shape().max_anisotropy;
  // Its counts, extrapolated to the tolerance, double (30 > T = 15): judged
  // on the 12 done instead, and no mesh step.
  const auto kept = p.update(balanced(12, 30, 30));
  EXPECT_NE(kept.text.find("on target with aggressive coarsening (12 its done <= 20)"), std::string::npos)
      << kept.text;
  EXPECT_EQ(p.amg().aggressive_levels, 1);
  EXPECT_DOUBLE_EQ(p.shape().max_anisotropy, a_max);
  EXPECT_DOUBLE_EQ(p.shape().alignment, 1.0);
  EXPECT_DOUBLE_EQ(kept.numbers.at("iterations_done"), 12);
  // 12 → 17 would reach 22 next cycle: off before it does, not again.
  const auto off = p.update(balanced(17, 40, 30));
  EXPECT_NE(off.text.find("slow with aggressive coarsening (17 its done, growing; limit 20)"), std::string::npos)
      << off.text;
  EXPECT_EQ(p.amg().aggressive_levels, 0);
  EXPECT_DOUBLE_EQ(p.shape().max_anisotropy, a_max) << "the count was aggressive coarsening's: no mesh step";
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
  EXPECT_NE(judged.text.find("second smoother sweep did not pay (14 its x 1.6 >= 20 before)"), std::string::npos)
      << judged.text;
  EXPECT_DOUBLE_EQ(judged.numbers.at("second_sweep_priced_iterations"), 1.6 * 14);
  EXPECT_DOUBLE_EQ(judged.numbers.at("second_sweep_iterations_before"), 20);
  const auto again = p.update(full(22));
  EXPECT_EQ(p.amg().sweeps, 1) << "failed once: not again (" << again.text << ")";

  // 24 → 12 iterations (19.2 priced): it pays, and stays.
  CoadaptationPolicy q(file_with(), 1.0);
  q.update(full(24));
  ASSERT_EQ(q.amg().sweeps, 2);
  const auto kept = q.update(full(12));
  EXPECT_EQ(q.amg().sweeps, 2) << kept.text;
  EXPECT_EQ(kept.text.find("did not pay"), std::string::npos) << kept.text;
  EXPECT_DOUBLE_EQ(kept.numbers.at("second_sweep_priced_iterations"), 1.6 * 12);
}

namespace {
ProblemFile suite_problem(const std::string& name, std::vector<std::string> sets) {
  sets.push_back("Output/vtu=false");
  return read_problem_file(test::problems_dir() + "/" + name + ".prm", sets);
}
}  // namespace

TEST(Loop, PoissonAdaptsAtTheOptimalRatesWithAccurateEstimates) {
  const ProblemFile f = suite_problem("poisson", {"Adaptation/cycles=6", "Adaptation/initial complexity=200"});
  StudyOptions o;
  o.output_dir = test::temp_dir().string();
  const StudyReport r = run_adaptive_study(f, o);
  ASSERT_EQ(r.cycles.size(), 6u);
  EXPECT_LE(study_rate(r, "error_L2", 1), -0.95);
  EXPECT_LE(study_rate(r, "error_H1", 1), -0.47);
  for (std::size_t k = 3; k < r.cycles.size(); ++k) {
    EXPECT_GE(*r.cycles[k].effectivity, 0.7);
    EXPECT_LE(*r.cycles[k].effectivity, 1.5);
  }
  for (std::size_t k = 1; k < r.cycles.size(); ++k) {
    const double target = 200 * std::pow(2.0, static_cast<double>(k) - 1);
    // The boundary's share of vertices is largest on the smallest mesh.
    EXPECT_NEAR(r.cycles[k].n_vertices, target, (k <= 2 ? 0.25 : 0.08) * target) << "cycle " << k;
    EXPECT_LE(r.cycles[k].solver.iterations, 20);
    EXPECT_FALSE(r.cycles[k].decision.empty());
  }
  EXPECT_TRUE(std::filesystem::exists(std::filesystem::path(o.output_dir) / "cycle-5.mesh"));
  EXPECT_TRUE(std::filesystem::exists(std::filesystem::path(o.output_dir) / "convergence.svg"));
}

TEST(Loop, DmpAnisoCoadaptedKeepsTheMaximumPrincipleAndErrorOnlyDoesNot) {
  StudyOptions o;
  o.write_cycle_files = false;
  const std::vector<std::string> sets{"Adaptation/cycles=5", "Adaptation/initial complexity=400"};
  const StudyReport co = run_adaptive_study(suite_problem("dmp-aniso", sets), o);
  auto eo_sets = sets;
  eo_sets.push_back("Co-adaptation/enabled=false");
  const StudyReport eo = run_adaptive_study(suite_problem("dmp-aniso", eo_sets), o);
  int eo_violations = 0, co_iterations = 0, eo_iterations = 0;
  for (std::size_t k = 1; k < co.cycles.size(); ++k) {
    EXPECT_EQ(co.cycles[k].coadaptation.at("bound_violations"), 0) << "cycle " << k;
    EXPECT_GE(co.cycles[k].coadaptation.at("u_h_min"), -1e-9);
    EXPECT_LE(co.cycles[k].coadaptation.at("u_h_max"), 2 + 1e-9);
    EXPECT_EQ(co.cycles[k].coadaptation.at("positive_offdiagonal"), 0) << "cycle " << k;
    // Within the policy's target (15) on every cycle (a cycle with aggressive
    // coarsening may take one more than error-only: cheaper set-up), fewer
    // than error-only over the cycles.
    EXPECT_LE(co.cycles[k].solver.iterations, 15) << "cycle " << k;
    co_iterations += co.cycles[k].solver.iterations;
    eo_iterations += eo.cycles[k].solver.iterations;
    eo_violations += static_cast<int>(eo.cycles[k].coadaptation.at("bound_violations"));
  }
  EXPECT_GT(eo_violations, 0) << "error-only meshes violate the maximum principle";
  EXPECT_LT(co_iterations, eo_iterations);
  // The vertices follow the error metric, only the connectivity is K⁻¹'s: at
  // 3.3k vertices the estimate is 1.09× error-only's (1.43× with the K⁻¹
  // shape imposed on the metric, which fails this; on the coarse first
  // cycles both are 1.5–3×).
  EXPECT_LE(*co.cycles.back().estimate, 1.25 * *eo.cycles.back().estimate);
}

// adapt --compare interleaves the two loops cycle by cycle: they share no
// state, so each gives what it gives alone.
TEST(Loop, InterleavedComparisonEqualsSeparateRuns) {
  const std::vector<std::string> sets{"Adaptation/cycles=4", "Adaptation/initial complexity=300"};
  auto eo_sets = sets;
  eo_sets.push_back("Co-adaptation/enabled=false");
  const ProblemFile co = suite_problem("smooth-aniso", sets), eo = suite_problem("smooth-aniso", eo_sets);
  StudyOptions o;
  o.write_cycle_files = false;
  auto untimed = [](StudyReport r) {
    for (auto& c : r.cycles) {
      c.times = {};
      c.solver.setup_s = c.solver.solve_s = 0;
    }
    return to_csv(r);
  };
  const auto [co_i, eo_i] = run_adaptive_comparison(co, o, eo, o);
  const std::string co_csv = untimed(run_adaptive_study(co, o)), eo_csv = untimed(run_adaptive_study(eo, o));
  EXPECT_EQ(untimed(co_i), co_csv);
  EXPECT_EQ(untimed(eo_i), eo_csv);
  EXPECT_NE(co_csv, eo_csv);  // the co-adapted loop does differ
  ASSERT_EQ(co_i.cycles.size(), 4u);
  ASSERT_EQ(eo_i.cycles.size(), 4u);
  EXPECT_EQ(eo_i.cycles[2].decision, "error-only");
}

TEST(Loop, SameInputGivesIdenticalTablesAndMeshes) {
  const ProblemFile f = suite_problem("smooth-aniso", {"Adaptation/cycles=4", "Adaptation/initial complexity=300"});
  std::string csv[2], mesh[2];
  for (int run = 0; run < 2; ++run) {
    StudyOptions o;
    o.output_dir = (test::temp_dir() / std::to_string(run)).string();
    std::filesystem::create_directories(o.output_dir);
    StudyReport r = run_adaptive_study(f, o);
    for (auto& c : r.cycles) {  // timings excluded
      c.times = {};
      c.solver.setup_s = c.solver.solve_s = 0;
    }
    csv[run] = to_csv(r);
    std::ifstream in(std::filesystem::path(o.output_dir) / "cycle-3.mesh");
    std::stringstream ss;
    ss << in.rdbuf();
    mesh[run] = ss.str();
  }
  EXPECT_EQ(csv[0], csv[1]);
  EXPECT_FALSE(mesh[0].empty());
  EXPECT_EQ(mesh[0], mesh[1]);
}

// Mitchell's Kellogg problem (examples/problems/kellogg.prm): a piecewise
// coefficient (x·y > 0 ? R : 1) on a .poly domain whose axes are interface
// segments. Every adapted mesh keeps the interfaces (marker 5, on the axes,
// total length 4), the refinement goes to the singular point, and the
// errors fall. (Its optimal rates need element sizes near N^-5 at the
// origin, many more cycles than a test affords.)
TEST(Loop, KelloggKeepsItsInterfacesAndRefinesAtTheSingularity) {
  const ProblemFile f = suite_problem("kellogg", {"Adaptation/cycles=5"});
  StudyOptions o;
  o.output_dir = test::temp_dir().string();
  const StudyReport r = run_adaptive_study(f, o);
  ASSERT_EQ(r.cycles.size(), 5u);
  double r_min_initial = 0;
  for (std::size_t k = 0; k < r.cycles.size(); ++k) {
    const Mesh m = read_mesh((std::filesystem::path(o.output_dir) / ("cycle-" + std::to_string(k) + ".mesh")).string());
    double length = 0;
    for (std::size_t e = 0; e < m.edges.size(); ++e) {
      if (m.edge_markers[e] != 5) continue;
      const Point2& a = m.points[m.edges[e][0]];
      const Point2& b = m.points[m.edges[e][1]];
      EXPECT_TRUE((a[0] == 0 && b[0] == 0) || (a[1] == 0 && b[1] == 0)) << "cycle " << k << " edge " << e;
      length += std::hypot(b[0] - a[0], b[1] - a[1]);
    }
    EXPECT_NEAR(length, 4.0, 1e-12) << "cycle " << k;
    EXPECT_EQ(MeshTopology(m).n_sides(), 4) << "cycle " << k;
    if (k > 0) {
      EXPECT_LT(*r.cycles[k].error_energy, *r.cycles[k - 1].error_energy) << "cycle " << k;
      EXPECT_LT(*r.cycles[k].error_L2, *r.cycles[k - 1].error_L2) << "cycle " << k;
    }
    double r_min = INFINITY;
    for (const auto& p : m.points)
      if (p[0] != 0 || p[1] != 0) r_min = std::min(r_min, std::hypot(p[0], p[1]));
    if (k == 0) r_min_initial = r_min;
    if (k + 1 == r.cycles.size()) {
      EXPECT_LT(r_min, r_min_initial / 50);  // measured: 0.2 -> 0.0013
    }
  }
  EXPECT_LE(study_rate(r, "error_energy", 1), -0.2);
  EXPECT_LE(study_rate(r, "error_L2", 1), -0.4);
}

// Balanced stopping: the co-adapted loop's AMG-PCG solves end at an
// algebraic error of Co-adaptation/stopping share × the predicted
// discretization error, not at Solver/tolerance.
TEST(Loop, BalancedStoppingSavesIterationsAndKeepsTheError) {
  StudyOptions o;
  o.write_cycle_files = false;
  const std::vector<std::string> sets{"Adaptation/cycles=5", "Adaptation/initial complexity=300"};
  for (const std::string name : {"poisson", "smooth-aniso"}) {
    auto full_sets = sets;
    full_sets.push_back("Co-adaptation/stopping share=0");
    const StudyReport balanced = run_adaptive_study(suite_problem(name, sets), o);
    const StudyReport full = run_adaptive_study(suite_problem(name, full_sets), o);
    ASSERT_EQ(balanced.cycles.size(), full.cycles.size());
    // Cycle 1 is the same mesh and matrix in both (cycle 0 has no
    // prediction and solves to the tolerance): the balanced stop's own
    // effect on the error, and the policy's extrapolated count.
    const auto& b1 = balanced.cycles[1];
    const auto& f1 = full.cycles[1];
    ASSERT_EQ(b1.n_vertices, f1.n_vertices) << name;
    EXPECT_TRUE(b1.solver.stopped_on_energy) << name;
    EXPECT_LT(b1.solver.iterations, f1.solver.iterations) << name;
    EXPECT_GT(b1.solver.relative_residual, 1e3 * f1.solver.relative_residual) << name;
    EXPECT_NEAR(*b1.error_L2, *f1.error_L2, 1e-3 * *f1.error_L2) << name;
    EXPECT_NEAR(*b1.error_H1, *f1.error_H1, 1e-3 * *f1.error_H1) << name;
    EXPECT_NEAR(b1.coadaptation.at("iterations_to_tolerance"), f1.solver.iterations, 2) << name;
    int its_balanced = 0, its_full = 0;
    for (std::size_t k = 1; k < balanced.cycles.size(); ++k) {
      const auto& c = balanced.cycles[k];
      its_balanced += c.solver.iterations;
      its_full += full.cycles[k].solver.iterations;
      // The check after the fact holds on every cycle: the algebraic error's
      // bound is at most twice the share of this cycle's estimate.
      ASSERT_TRUE(c.coadaptation.count("stopping_share")) << name << " cycle " << k;
      EXPECT_LE(c.coadaptation.at("stopping_share"), 2 * 0.001) << name << " cycle " << k;
      EXPECT_GT(c.coadaptation.at("stopping_energy_tolerance"), 0) << name << " cycle " << k;
    }
    EXPECT_LE(its_balanced, 0.75 * its_full) << name;
    // The same errors as long as the meshes are built for the same shape
    // targets (the balanced run judges the iterations it extrapolates, the
    // full run those it did: the policy's decisions may part later, and
    // with them the meshes); the solutions' algebraic errors still move
    // the recovered Hessians, and the meshes, a little.
    int same = 0;
    for (std::size_t k = 1; k < balanced.cycles.size(); ++k) {
      const auto& b = balanced.cycles[k];
      const auto& f = full.cycles[k];
      // (Each cycle records the targets it decided for the next.)
      bool targets = true;
      for (const char* key : {"a_max", "alignment", "k_delaunay"})
        targets = targets && balanced.cycles[k - 1].coadaptation.at(key) == full.cycles[k - 1].coadaptation.at(key);
      if (!targets) break;
      ++same;
      EXPECT_NEAR(*b.error_L2, *f.error_L2, 0.05 * *f.error_L2) << name << " cycle " << k;
      EXPECT_NEAR(*b.error_H1, *f.error_H1, 0.05 * *f.error_H1) << name << " cycle " << k;
    }
    EXPECT_GE(same, 3) << name;
  }
}
